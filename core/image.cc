#include "core/image.h"

#include <cstring>
#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace mugen {

namespace {

struct FormatInfo {
  PixelFormat format;
  const char* name;
  int bytes;
};

constexpr FormatInfo kFormats[] = {
    {PixelFormat::kRgb8, "RGB8", 3},         {PixelFormat::kMono8, "Mono8", 1},
    {PixelFormat::kMono16, "Mono16", 2},     {PixelFormat::kBayerRG8, "BayerRG8", 1},
    {PixelFormat::kBayerGR8, "BayerGR8", 1}, {PixelFormat::kBayerGB8, "BayerGB8", 1},
    {PixelFormat::kBayerBG8, "BayerBG8", 1},
};

const FormatInfo* info(PixelFormat f) {
  for (const auto& i : kFormats)
    if (i.format == f) return &i;
  return nullptr;
}

// OpenCV names a Bayer pattern by the second row's second and third pixels, GenICam by the
// first row's first two: GenICam RG (R G / G B) is OpenCV's BG.
int demosaicCode(PixelFormat f) {
  switch (f) {
    case PixelFormat::kBayerRG8: return cv::COLOR_BayerBG2RGB;
    case PixelFormat::kBayerGR8: return cv::COLOR_BayerGB2RGB;
    case PixelFormat::kBayerGB8: return cv::COLOR_BayerGR2RGB;
    case PixelFormat::kBayerBG8: return cv::COLOR_BayerRG2RGB;
    default: return -1;
  }
}

}  // namespace

const char* pixelFormatName(PixelFormat f) {
  const FormatInfo* i = info(f);
  return i ? i->name : "unknown";
}

bool parsePixelFormat(const std::string& name, PixelFormat* out) {
  for (const auto& i : kFormats)
    if (name == i.name) {
      *out = i.format;
      return true;
    }
  return false;
}

int bytesPerPixel(PixelFormat f) {
  const FormatInfo* i = info(f);
  return i ? i->bytes : 0;
}

Image toRgb8(const Image& img) {
  MUGEN_CHECK(info(img.format), "image",
              "unknown pixel format " << static_cast<uint32_t>(img.format));
  MUGEN_CHECK(img.width > 0 && img.height > 0, "image",
              "size must be positive (got " << img.width << "x" << img.height << ")");
  MUGEN_CHECK(img.data.size() == img.expectedSize(), "image",
              pixelFormatName(img.format)
                  << " " << img.width << "x" << img.height << " needs " << img.expectedSize()
                  << " bytes, has " << img.data.size());
  Image out;
  out.width = img.width;
  out.height = img.height;
  out.format = PixelFormat::kRgb8;
  if (img.format == PixelFormat::kRgb8) {
    out.data = img.data;
    return out;
  }
  out.data.resize(out.expectedSize());
  const size_t n = static_cast<size_t>(img.width) * img.height;
  switch (img.format) {
    case PixelFormat::kMono8:
      for (size_t i = 0; i < n; ++i) std::memset(&out.data[3 * i], img.data[i], 3);
      break;
    case PixelFormat::kMono16:
      // Little-endian: the high byte is the second one.
      for (size_t i = 0; i < n; ++i) std::memset(&out.data[3 * i], img.data[2 * i + 1], 3);
      break;
    default: {
      const cv::Mat raw(img.height, img.width, CV_8UC1, const_cast<uint8_t*>(img.data.data()));
      cv::Mat rgb(img.height, img.width, CV_8UC3, out.data.data());
      cv::cvtColor(raw, rgb, demosaicCode(img.format));
      MUGEN_CHECK(rgb.data == out.data.data(), "image", "demosaic reallocated its output");
      break;
    }
  }
  return out;
}

}  // namespace mugen
