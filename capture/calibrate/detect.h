// Finding the calibration board in one image: OpenCV's checkerboard detector, sub-pixel corner
// refinement, and the checks that keep bad views out of a calibration (partial, blurry, a board
// with more squares than the spec says). Corners come back in the spec's order (board.h), read
// the same way by every camera whichever way up the board was.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "capture/calibrate/board.h"
#include "core/image.h"

namespace mugen::calib {

enum class DetectMethod { kClassic, kSectorBased };  // findChessboardCorners(+SB)

struct DetectOptions {
  DetectMethod method = DetectMethod::kClassic;
  // Blurry: OpenCV's estimateChessboardSharpness (the width of the black-white edges, pixels)
  // above this.
  double max_edge_width_px = 4.0;
  // Partial: an inner corner closer than this to the image border, or an outer square leaving
  // the image (the board is cut off).
  double border_px = 3.0;
};

enum class DetectStatus { kFound, kNoBoard, kPartial, kBlurry, kLargerBoard };
const char* detectStatusName(DetectStatus s);

struct Detection {
  DetectStatus status = DetectStatus::kNoBoard;
  std::vector<Eigen::Vector2d> corners;  // spec order; filled whenever the grid was found
  double edge_width_px = 0;              // sharpness (smaller is sharper); 0 when not measured
  std::string reason;                    // why the view was rejected
  bool ok() const { return status == DetectStatus::kFound; }
};

Detection detectBoard(const Image& image, const BoardSpec& board, const DetectOptions& options = {});

}  // namespace mugen::calib
