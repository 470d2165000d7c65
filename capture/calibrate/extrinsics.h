// Extrinsic calibration of a whole rig from a take of the board moved through the capture
// volume: the board's pose in every view (PnP with the cameras' intrinsics), camera poses
// initialized along a spanning tree of the graph of cameras that saw the board together
// (starting from the reference camera, one that saw the floor pose), then a joint bundle
// adjustment of every camera and board pose. The floor pose (the board lying face up on the
// floor) fixes the world: +Z up, metres, floor at z = 0 (BoardSpec::worldFromFloorBoard).
#pragma once

#include <Eigen/Geometry>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "capture/calibrate/board.h"
#include "capture/calibrate/bundle.h"
#include "capture/calibrate/detect.h"
#include "core/rig.h"

namespace mugen::calib {

struct RigObservation {
  int camera = 0;      // index into the cameras
  uint32_t frame = 0;  // frame set
  std::vector<Eigen::Vector2d> corners;  // spec order
};

struct ExtrinsicsOptions {
  DetectOptions detect;
  uint32_t floor_frame = 0;       // the frame set with the board lying on the floor
  RefineIntrinsics refine = RefineIntrinsics::kPinhole;  // what the adjustment may change
  double max_pnp_rms_px = 2.0;    // a view its own board pose fits worse than this is left out
  // After the first adjustment, views whose RMS exceeds this many times the median (and 1 px)
  // are dropped and the adjustment runs again.
  double outlier_factor = 5.0;
  std::optional<Eigen::AlignedBox3d> capture_volume;  // else the take's rig.json's, if any
  bool progress = true;
};

struct CameraQuality {
  std::string name;
  int views = 0;                // frame sets whose board entered the adjustment
  int rejected = 0;             // detections left out (partial, blurry, bad fit, outlier)
  double rms_px = 0, max_px = 0;  // after the adjustment
  std::string initialized_from;   // the tree parent ("floor" for the reference camera)
  int tree_shared_views = 0;      // views shared with the parent
  std::vector<std::string> shares_with;
  double volume_coverage = 0;  // fraction of sample points of the capture volume it sees
};

struct ExtrinsicsResult {
  Rig rig;
  std::vector<CameraQuality> cameras;
  std::vector<std::vector<int>> shared_views;  // [i][j]: frame sets cameras i and j both used
  std::string reference_camera;
  uint32_t frames = 0, frames_used = 0;
  BundleResult bundle;
  double initial_rms_px = 0, rms_px = 0;  // all views, after initialization / adjustment
  std::map<uint32_t, Eigen::Isometry3d> world_from_board;  // per frame set used
};

// The solver on detections already made. `intrinsics` gives every camera's name, size and
// intrinsics (poses ignored), in rig order. Throws mugen::Error naming the camera that never
// sees the board or cannot be connected to the reference camera, and the floor frame when no
// camera sees it.
ExtrinsicsResult solveExtrinsics(const std::vector<Camera>& intrinsics, const BoardSpec& board,
                                 const std::vector<RigObservation>& observations,
                                 uint32_t frame_count, const ExtrinsicsOptions& options);

// Intrinsics of the take's cameras from `dir`/<camera>.json (what `calibrate intrinsics`
// writes: a rig.json holding that camera). Throws mugen::Error naming the camera when its file
// is missing, holds another camera, or its image size differs from the take's.
std::vector<Camera> loadIntrinsics(const std::string& dir, const Rig& take_rig);

// Detects the board in every image of the take (in parallel) and solves.
ExtrinsicsResult calibrateExtrinsics(const std::string& take_dir, const BoardSpec& board,
                                     const std::vector<Camera>& intrinsics,
                                     const ExtrinsicsOptions& options);

nlohmann::json toJson(const ExtrinsicsResult& r);

// Fraction of a grid of points in the volume that `cam` sees (in front, inside its image).
double volumeCoverage(const Camera& cam, const Eigen::AlignedBox3d& volume, int steps = 9);

}  // namespace mugen::calib
