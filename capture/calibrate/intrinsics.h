// Intrinsic calibration of one camera from views of the board: focal lengths, principal point
// and OpenCV's five distortion coefficients (k1 k2 p1 p2 k3), with the per-view reprojection
// error and how well the corners covered the image.
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "capture/calibrate/board.h"
#include "capture/calibrate/detect.h"
#include "core/camera.h"

namespace mugen::calib {

struct IntrinsicsOptions {
  std::string camera_name;  // names the camera in the output and in every error
  DetectOptions detect;
  int min_views = 4;
  // Corners should reach within this fraction of the image size of every border: distortion is
  // largest there and is only extrapolated where no corner was seen.
  double edge_fraction = 0.12;
  // Views whose reprojection RMS exceeds this many times the median (and 1 px) are dropped and
  // the calibration is run again without them.
  double outlier_factor = 4.0;
  bool progress = true;
};

struct ViewResult {
  std::string source;  // file name
  DetectStatus status = DetectStatus::kNoBoard;
  std::string reason;
  double edge_width_px = 0;
  double rms_px = -1;  // reprojection RMS after calibration; -1 when the view was not used
  bool used = false;
};

struct IntrinsicsResult {
  Camera camera;  // intrinsics; cam_from_world is the identity
  double rms_px = 0;
  std::vector<ViewResult> views;
  int used_views = 0;
  Eigen::AlignedBox2d corner_box;  // every used corner, pixels
  double grid_coverage = 0;        // fraction of an 8x6 grid of image cells holding a corner
  std::vector<std::string> warnings;
};

// One view of the board as detected: the image it came from and its corners (spec order).
struct BoardView {
  std::string source;
  std::vector<Eigen::Vector2d> corners;
};

// Calibrates from detections already made (all of one camera, `width` x `height`). Throws
// mugen::Error naming the camera when fewer than min_views remain.
IntrinsicsResult calibrateFromViews(const std::vector<BoardView>& views, int width, int height,
                                    const BoardSpec& board, const IntrinsicsOptions& options);

// Every .png/.jpg/.jpeg/.bmp/.tif/.tiff in `dir` (sorted by name), detected in parallel. Throws
// mugen::Error naming the camera and folder when there are no images, sizes differ, or the board
// is found in too few (saying why: none found, the spec's corner count looks wrong, blurry,
// partial).
IntrinsicsResult calibrateIntrinsicsFromImages(const std::string& dir, const BoardSpec& board,
                                               const IntrinsicsOptions& options);

nlohmann::json toJson(const IntrinsicsResult& r);

}  // namespace mugen::calib
