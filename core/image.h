// A camera image as it came off the sensor or the renderer, kept losslessly. Raw Bayer and mono
// frames stay raw with their format recorded; conversion to RGB happens on read.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace mugen {

enum class PixelFormat : uint32_t {
  kRgb8 = 1,      // 3 bytes per pixel, R G B
  kMono8 = 2,     // 1 byte per pixel
  kMono16 = 3,    // 2 bytes per pixel, little-endian
  kBayerRG8 = 4,  // 1 byte per pixel, GenICam names (first row R G ...)
  kBayerGR8 = 5,
  kBayerGB8 = 6,
  kBayerBG8 = 7,
};

const char* pixelFormatName(PixelFormat f);           // GenICam name: "RGB8", "BayerRG8", ...
bool parsePixelFormat(const std::string& name, PixelFormat* out);  // inverse; false if unknown
int bytesPerPixel(PixelFormat f);

struct Image {
  int width = 0, height = 0;
  PixelFormat format = PixelFormat::kRgb8;
  std::vector<uint8_t> data;  // row-major, no padding: width * height * bytesPerPixel

  size_t expectedSize() const {
    return static_cast<size_t>(width) * height * bytesPerPixel(format);
  }
  bool empty() const { return data.empty(); }
};

// Any supported format -> packed RGB8 (demosaics Bayer, replicates mono, shifts mono16).
Image toRgb8(const Image& img);

}  // namespace mugen
