// Drawing a calibration board into a studio camera's picture: exact ray casting of the board
// plane through the camera's distorted lens, supersampled only where a pixel straddles an edge,
// so that corners land where Camera::project puts them to a few hundredths of a pixel (the GL
// renderer's per-vertex distortion and 8-bit textures would not). CPU only.
#pragma once

#include <Eigen/Geometry>
#include <vector>

#include "capture/calibrate/board.h"
#include "core/camera.h"
#include "core/image.h"

namespace mugen::studio {

struct BoardLook {
  double white = 0.84, black = 0.07;  // reflectance of the squares and margin
  double back = 0.30;                 // the unprinted back
  double ambient = 0.55;              // light: ambient + (1 - ambient) * |cos| to the camera
};

class BoardRenderer {
 public:
  // Caches the camera's undistorted rays at every pixel corner.
  explicit BoardRenderer(const Camera& camera);

  const Camera& camera() const { return cam_; }

  // Draws the board (world_from_board; its printed face is the -z side) over `image` (RGB8 of
  // the camera's size). `supersample`^2 samples in pixels that straddle an edge.
  void draw(const calib::BoardSpec& board, const Eigen::Isometry3d& world_from_board,
            Image& image, int supersample = 8, const BoardLook& look = {}) const;

 private:
  Eigen::Vector2f rayAt(double u, double v) const;  // u, v in corner-grid units (pixel + 0.5)
  Camera cam_;
  std::vector<Eigen::Vector2f> rays_;  // (width + 1) x (height + 1), normalized, undistorted
};

// Adds Gaussian noise (sigma in 8-bit levels), deterministic for a seed; then clamps.
void addSensorNoise(Image& image, double sigma, uint64_t seed);

}  // namespace mugen::studio
