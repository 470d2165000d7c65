// The capture volume when neither the rig nor the config names one: the space that enough
// cameras see, above the floor and up to a person's reach, tightened to where the take's
// silhouettes carve something. docs/reconstruction.md ("Capture volume") gives the rule.
#pragma once

#include <Eigen/Geometry>
#include <functional>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <vector>

#include "core/camera.h"
#include "preprocess/reconstruct/config.h"
#include "preprocess/reconstruct/mask.h"

namespace mugen::reconstruct {

struct VolumeRule {
  double floor_z = 0.0;      // the floor (world z)
  double reach_z = 2.5;      // a person's reach, arms raised (metres above the floor)
  double step = 0.05;        // sampling step of the seen space (metres)
  double coarse_voxel = 0.04;  // voxel of the coarse carve that tightens it
  double margin = 0.10;      // added around the coarse hull (its voxels, motion between samples)
  int max_samples = 16;      // frames carved to tighten (evenly spaced, first and last included)
  double extent_growth = 0.1;  // the cameras' horizontal extent grown by this x their spread
  double tighten_view_share = 1.0 / 3;  // the coarse carve's min_views: this share of the rig
  // Coarse voxels seen by fewer than this share of the best-seen one's cameras are left out of
  // the box: with few cameras, two silhouettes' cones also meet in phantoms far from the body.
  double phantom_view_share = 0.6;
  double top_margin = 0.25;  // added above the coarse hull: a raised hand is thinner than its voxels
};

// The bounding box of the grid points between floor_z and reach_z that at least `min_views`
// cameras see (in front of the camera and inside its image), searched over the cameras' centres'
// horizontal extent (grown by extent_growth x their mean distance from their middle). Empty
// (nullopt) when no point is seen by that many.
std::optional<Eigen::AlignedBox3d> viewedVolume(const std::vector<Camera>& cameras, int min_views,
                                                const VolumeRule& rule = {});

struct DerivedVolume {
  Eigen::AlignedBox3d viewed;   // viewedVolume()
  Eigen::AlignedBox3d box;      // tightened: what the carve covers
  std::vector<uint32_t> frames_sampled;
  size_t coarse_voxels = 0;     // union over the sampled frames
  nlohmann::json toJson() const;
};

// viewedVolume() tightened by a coarse carve of the silhouettes of the sampled frames of
// [0, frame_count), each voxel seen by at least tighten_view_share of the cameras (and
// carve.min_views): the union of their hulls' bounding boxes grown by rule.margin, kept inside
// the viewed box (and never below the floor). `silhouettes(f)` gives frame f's, one per camera.
// Throws mugen::Error when no point is seen by min_views cameras or no sampled frame carves
// anything.
DerivedVolume deriveCaptureVolume(const std::vector<Camera>& cameras, const CarveParams& carve,
                                  uint32_t frame_count,
                                  const std::function<std::vector<Mask>(uint32_t)>& silhouettes,
                                  const VolumeRule& rule = {});

}  // namespace mugen::reconstruct
