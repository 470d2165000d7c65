// Test helpers: images of a given size, blank or of one colour.
#pragma once

#include <cstdint>

#include "core/image.h"

namespace mugen::test {

// A width x height image of `format`, every byte zero.
inline Image blankImage(int width, int height, PixelFormat format = PixelFormat::kRgb8) {
  Image img{width, height, format, {}};
  img.data.resize(img.expectedSize());
  return img;
}

// An RGB8 image of one colour.
inline Image solidImage(int width, int height, uint8_t r, uint8_t g, uint8_t b) {
  Image img = blankImage(width, height);
  for (size_t i = 0; i < img.data.size(); i += 3) img.data[i] = r, img.data[i + 1] = g, img.data[i + 2] = b;
  return img;
}

}  // namespace mugen::test
