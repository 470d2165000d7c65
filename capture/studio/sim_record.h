// Recording a take in the virtual studio: an actor's motion rendered through a rig, written with
// TakeWriter exactly as real cameras would be (source "sim"), plus background plates and the
// ground truth real cameras cannot give (ground_truth/: world mesh PLY, joints JSON, and the
// actor's mask per camera).
#pragma once

#include <cstdint>
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "capture/studio/actor.h"
#include "capture/studio/degrade.h"
#include "core/rig.h"
#include "core/take.h"

namespace mugen::studio {

struct SimRecordOptions {
  std::string actor = "builtin";  // "builtin" or a .glb/.gltf path
  std::string motion;
  uint32_t frames = 0;
  double fps = 30;
  double start_s = 0;
  ActorPlacement placement;
  std::string rig_path;
  // Scales every camera's image and intrinsics (pixel centres kept), e.g. 0.5 films through the
  // rig at half resolution: a cheaper take through the same camera layout.
  double image_scale = 1;
  std::string out_dir;
  double noise_sigma = 0;  // 8-bit levels; after the lens blur when there is one
  // Real-camera conditions applied to every frame (degrade.h): lens blur, exposure between
  // cameras and over time, lossy video. Its noise_sigma and seed are taken from the above.
  DegradeOptions degrade;
  int samples = 4;         // MSAA
  bool masks = true;       // ground_truth/masks/<cam>/frame_NNNNNN.png
  // ground_truth/lit/frame_NNNNNN.ply: the actor's surface in the colours the studio's light
  // gives it (lighting.h), what colour from the pictures can be held to. Off by default: about
  // 50 ms of CPU per frame set (the key light's shadow map rasterized on the CPU).
  bool lit_ground_truth = false;
  uint32_t seed = 1;
  bool progress = true;
  FrameEncoding encoding = defaultFrameEncoding();  // how the take stores its frames
};

struct SimRecordResult {
  uint32_t frame_sets = 0;
  size_t cameras = 0;
  double seconds = 0;         // the whole recording
  double render_seconds = 0;  // GL rendering and readback (frame sets only)
  double frame_sets_per_second = 0;
  double min_height_m = 0, max_height_m = 0;  // the actor's z extent over the take
};

// Throws mugen::Error for a bad actor file, an unknown motion, a rig that cannot be read or
// whose cameras do not see the capture volume, an existing take in out_dir, or a write failure
// (the take is then finished as "aborted" with the reason).
SimRecordResult recordSimTake(const SimRecordOptions& options);

// The rig with every camera's image size and intrinsics scaled (SimRecordOptions::image_scale).
// Throws mugen::Error for a scale outside (0, 4] or one that leaves a camera without pixels.
Rig scaleRigImages(Rig rig, double scale);

nlohmann::json toJson(const SimRecordResult& r);

// ground_truth/ file names for frame set i: the actor's mask per camera, and its surface in the
// colours the studio's cameras record (lit by the studio's light, lighting.h; the albedo is in
// TakeReader::groundTruthMeshPath).
std::string groundTruthMaskPath(const std::string& take_dir, const std::string& camera,
                                uint32_t frame);
std::string groundTruthLitMeshPath(const std::string& take_dir, uint32_t frame);

// take.json's header for a virtual-studio take through `rig`: one RGB8 camera per rig camera,
// serial "sim:NAME", ground truth present.
TakeInfo simTakeInfo(const Rig& rig, double fps);

}  // namespace mugen::studio
