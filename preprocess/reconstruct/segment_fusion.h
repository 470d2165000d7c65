// Silhouette-cue fusion: a camera whose silhouette misses part of the performer (a costume or
// skin of the floor's hue, read as the floor in shadow) must not carve that part away when the
// other cameras clearly see it. After Franco and Boyer's fusion of silhouette cues: each camera's
// pixel is a cue of three grades (clear foreground, ambiguous, clear background), and a voxel is
// occupied when no camera clearly rules it out and most of the cameras that see it clearly see
// it. The ambiguous pixels of the voxels so rescued are added to the cameras' silhouettes, which
// the ordinary carve, refinement and colouring then use. Shadows on the floor are ambiguous in
// every camera and stay out. Includes OpenVDB: only for reconstruct's own .cc files.
#pragma once

#include <Eigen/Geometry>
#include <vector>

#include "core/image.h"
#include "core/rig.h"
#include "preprocess/reconstruct/config.h"
#include "preprocess/reconstruct/mask.h"

namespace mugen::reconstruct {

// The pixels the background test takes for background only because they could be the plate in
// shadow: the same chroma as the plate, brightness ratio in [shadow_min, alpha_max). RGB8 image
// and plate of one size (segment.h checks them); the same blur as the segmentation.
Mask ambiguousPixels(const Image& image, const Image& plate, const SegmentParams& params,
                     double alpha_max);

struct FusionStats {
  size_t voxels_lenient = 0;  // hull of clear-or-ambiguous silhouettes
  size_t voxels_rescued = 0;  // kept although some camera saw them only as ambiguous
  std::vector<size_t> restored_px;  // per camera: ambiguous pixels added to its silhouette
};

// The fused silhouettes: clear[i] (the segmentation's, cleaned) grown by the ambiguous pixels
// (ambiguous[i]; may be empty for a camera without a plate) that rescued voxels project to.
// Throws mugen::Error when counts or sizes disagree.
std::vector<Mask> fuseSilhouettes(const std::vector<Camera>& cameras,
                                  const std::vector<Mask>& clear,
                                  const std::vector<Mask>& ambiguous,
                                  const Eigen::AlignedBox3d& volume, const CarveParams& carve,
                                  const FusionParams& params, FusionStats* stats = nullptr);

// One frame: the ambiguous pixels of every camera segmented against a plate (method
// "background"), fused with the segmentation's silhouettes `clear`. config.fusion says how.
std::vector<Mask> fuseFrameSilhouettes(const Rig& rig, const std::vector<Image>& images,
                                       const std::vector<Image>& plates,
                                       const ReconstructConfig& config,
                                       const std::vector<Mask>& clear,
                                       const Eigen::AlignedBox3d& volume,
                                       FusionStats* stats = nullptr);

}  // namespace mugen::reconstruct
