// One take to one clip: per frame, segment every camera against its plate, carve the visual
// hull, mesh it, colour it, thin it (when a skeleton hook is given), and append the frame to the
// clip. Frames run in parallel (TBB); the clip's frames stay in take order.
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>  // core/mesh.h needs AlignedBox3f

#include "core/clip.h"
#include "core/image.h"
#include "core/rig.h"
#include "preprocess/reconstruct/config.h"
#include "preprocess/reconstruct/mask.h"

namespace mugen::reconstruct {

// Thins one frame's voxel grid (the OpenVDB stream stored in ClipFrame::volume). `where` names
// the frame for errors. Without a hook the frames' skeletons are left invalid.
using SkeletonHook =
    std::function<Skeleton(const std::vector<uint8_t>& volume_stream, const std::string& where)>;

struct FrameTimings {
  double segment_s = 0, carve_s = 0, surface_s = 0, colour_s = 0, skeleton_s = 0, encode_s = 0;
};

struct FrameReport {
  uint32_t frame = 0;
  FrameTimings timings;
  std::vector<size_t> foreground_px;  // per camera
  size_t cells_tested = 0, voxels_tested = 0, voxels = 0;
  size_t vertices = 0, triangles = 0;
  int components = 0, components_removed = 0;
  bool closed = false;
  size_t vertices_seen = 0, vertices_filled = 0;
  size_t vertices_refined = 0;  // moved onto the silhouette boundary (refineToSilhouettes)
  bool skeleton_valid = false;
  // Silhouette-cue fusion (config fusion.enabled): voxels rescued, pixels added per camera.
  size_t fusion_voxels_rescued = 0;
  std::vector<size_t> fusion_restored_px;
  nlohmann::json toJson() const;
};

// Everything one frame needs, already read: images[i], plates[i] and masks[i] belong to
// rig.cameras[i] (plates may hold empty images for the threshold and mask methods; masks, Mono8,
// only for the cameras segmented by method "mask", and may be empty when none is).
struct FrameInput {
  uint32_t frame = 0;
  double timestamp = 0;
  std::vector<Image> images;
  std::vector<Image> plates;
  std::vector<Image> masks;
};

// Every camera's silhouette of one frame by its segmentation method; foreground pixel counts
// per camera into *foreground_px when given.
std::vector<Mask> segmentFrame(const Rig& rig, const FrameInput& input,
                               const ReconstructConfig& config,
                               std::vector<size_t>* foreground_px = nullptr);

struct FrameOutput {
  ClipFrame clip_frame;
  std::vector<Mask> silhouettes;
  FrameReport report;
};

// Reconstructs one frame. Throws mugen::Error naming the frame and camera on bad input.
FrameOutput reconstructFrame(const Rig& rig, const FrameInput& input,
                             const ReconstructConfig& config, const Eigen::AlignedBox3d& volume,
                             const SkeletonHook& skeleton = nullptr);

struct ReconstructOptions {
  std::string take_dir;
  std::string out_path;
  std::optional<double> voxel_size;  // overrides the config
  uint32_t first_frame = 0;
  std::optional<uint32_t> end_frame;  // one past the last; the take's end when absent
  int threads = 0;                    // 0: all cores
  std::string masks_dir;              // when set, silhouettes written as PNG per frame/camera
  bool progress = true;
};

// The whole take. Returns the report (also what --report writes). With on_error "skip" a bad
// frame is left out of the clip and listed under "skipped"; with "fail" the first bad frame
// throws and no clip is written.
nlohmann::json reconstructTake(const ReconstructOptions& options, const ReconstructConfig& config,
                               const SkeletonHook& skeleton = nullptr);

// The config's capture volume, else the rig's; an error naming both when neither has one.
// reconstructTake() derives one from the cameras and the take in that case (volume.h).
Eigen::AlignedBox3d captureVolume(const Rig& rig, const ReconstructConfig& config);

// "A:B" (B exclusive), "A:" (to the end), "A" (one frame). Throws mugen::Error on bad syntax.
void parseFrameRange(const std::string& text, uint32_t* first, std::optional<uint32_t>* end);

}  // namespace mugen::reconstruct
