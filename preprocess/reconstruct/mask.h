// A silhouette: one byte per pixel, 255 where the performer is and 0 elsewhere. Kept free of
// OpenCV so that the carve, the tests and the exporters can share it cheaply.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace mugen::reconstruct {

struct Mask {
  int width = 0, height = 0;
  std::vector<uint8_t> data;  // row-major, 0 or 255

  Mask() = default;
  Mask(int w, int h) : width(w), height(h), data(static_cast<size_t>(w) * h, 0) {}
  bool at(int x, int y) const { return data[static_cast<size_t>(y) * width + x] != 0; }
  size_t count() const;  // foreground pixels
};

// Intersection over union of two masks of the same size (1 when both are empty).
double maskIoU(const Mask& a, const Mask& b);

// PNG, 8-bit grey, written atomically; and read back (any PNG, thresholded at 128).
void writeMaskPng(const std::string& path, const Mask& mask);
Mask readMaskPng(const std::string& path);

}  // namespace mugen::reconstruct
