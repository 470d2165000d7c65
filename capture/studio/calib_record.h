// The virtual studio's calibration recordings, with the truth real studios lack:
//  - a calibration take: the board lying on the floor (frame set 0, the pose that fixes the
//    world), then moved through the capture volume, filmed by every camera of the rig at once;
//    the true board poses in ground_truth/board_poses.json;
//  - intrinsics image folders: per camera, views of the board held close enough to fill much of
//    the picture, out to its edges (DIR/<camera>/view_NNN.png, truth in DIR/ground_truth/).
// The board is ray cast exactly through each lens (board_render.h) over the studio's room.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json_fwd.hpp>

#include "capture/calibrate/board.h"
#include "core/rig.h"

namespace mugen::studio {

struct CalibrationRecordOptions {
  std::string rig_path;
  calib::BoardSpec board;
  uint32_t seed = 1;
  double noise_sigma = 1.0;  // 8-bit levels
  int supersample = 8;       // per axis, in pixels on an edge
  bool room = true;          // draw over the studio's room (GL); else plain grey
  bool progress = true;
  // Take:
  std::string take_dir;  // empty: no take
  uint32_t poses = 24;   // moving poses after the floor pose
  int min_cameras = 2;   // each moving pose is seen whole by at least this many cameras
  // Intrinsics images:
  std::string intrinsics_dir;         // empty: none
  uint32_t views = 12;                // per camera
  std::vector<std::string> cameras;   // empty: every camera of the rig
};

struct CalibrationRecordResult {
  uint32_t frame_sets = 0;
  size_t cameras = 0;
  std::vector<int> views_per_camera;  // frame sets in which each camera sees the whole board
  uint32_t intrinsics_images = 0;
  double seconds = 0;
};

// Throws mugen::Error for an unreadable rig, an existing take, no pose the cameras can see, or a
// write failure.
CalibrationRecordResult recordCalibration(const CalibrationRecordOptions& options);

nlohmann::json toJson(const CalibrationRecordResult& r);

// Whether `cam` sees the whole printed side of the board (squares and half the white margin
// inside the image by `margin` pixels, the face towards the camera, not too oblique).
bool boardFullyVisible(const Camera& cam, const calib::BoardSpec& board,
                       const Eigen::Isometry3d& world_from_board, double margin_px = 4);

// The take's board poses: the floor pose (BoardSpec::worldFromFloorBoard), then `count` poses
// spread through the rig's capture volume, facing every way in turn, each chosen (of many
// random tries) to be seen whole by at least `min_cameras` cameras where possible. Deterministic
// for a seed. Throws mugen::Error naming `where` when no camera sees the board anywhere.
std::vector<Eigen::Isometry3d> calibrationPoses(const Rig& rig, const calib::BoardSpec& board,
                                               uint32_t count, uint32_t seed, int min_cameras,
                                               const std::string& where);

// Reads ground_truth/board_poses.json of a calibration take: world_from_board by frame set.
std::vector<Eigen::Isometry3d> readGroundTruthBoardPoses(const std::string& take_dir);

}  // namespace mugen::studio
