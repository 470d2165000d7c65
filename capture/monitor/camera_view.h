// One camera as the monitor sees it: the newest frame reduced to a small RGB image, its
// silhouette by background subtraction against the plate, and the exposure and focus figures
// behind the tile's warnings.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/image.h"

namespace mugen::capture::monitor {

struct ViewThresholds {
  int silhouette_diff = 25;      // a reduced pixel whose channels differ more from the plate is performer
  double clipped_share = 0.02;   // warn when more of the image is at 250 or above
  double dark_mean = 30;         // warn when the mean level is below this
  double min_sharpness = 2.0;    // warn when the mean |Laplacian| of the luma is below this
};

struct CameraView {
  std::string name;
  int scale = 1;  // reduction factor of rgb and mask
  int width = 0, height = 0;  // reduced size
  std::vector<uint8_t> rgb, plate_rgb, mask;  // plate_rgb empty without a plate; mask empty then too
  uint64_t frame_count = 0, frames_seen = 0;
  double mean = 0, clipped = 0, sharpness = 0;  // level 0..255, share at >= 250, mean |Laplacian|
  double silhouette_share = 0;
  std::vector<std::string> warnings;  // exposure and focus (from the image), drops (from status)
  std::vector<std::string> image_warnings;  // the last measured exposure and focus warnings
};

// Any supported format -> RGB8 reduced by `scale` (box average; Bayer cells averaged per colour).
void reduceToRgb(const uint8_t* data, int img_width, int img_height, PixelFormat format, int scale, int* width,
                 int* height, std::vector<uint8_t>* rgb);
inline void reduceToRgb(const Image& img, int scale, int* width, int* height, std::vector<uint8_t>* rgb) {
  reduceToRgb(img.data.data(), img.width, img.height, img.format, scale, width, height, rgb);
}

// Reduces the frame and, with `measure`, measures exposure and focus on it at full resolution
// (every eighth row) and sets the warnings from them.
void updateView(const Image& img, const ViewThresholds& t, CameraView* v, bool measure = true);
void setPlate(const Image& plate, CameraView* v);
// Silhouette of the reduced image against the reduced plate (nothing without a plate), with
// isolated pixels removed.
void segmentView(const ViewThresholds& t, CameraView* v);

}  // namespace mugen::capture::monitor
