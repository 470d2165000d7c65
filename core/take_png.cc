#include "core/take_png.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/image_cv.h"

namespace mugen::take_detail {

std::string encodePlatePng(const Image& img, const std::string& where) {
  MUGEN_CHECK(img.data.size() == img.expectedSize() && img.width > 0, where,
              "plate has " << img.data.size() << " bytes for " << img.width << "x" << img.height);
  cv::Mat m;
  std::vector<uint8_t> copy = img.data;
  if (img.format == PixelFormat::kRgb8) {
    cv::Mat rgb(img.height, img.width, CV_8UC3, copy.data());
    cv::cvtColor(rgb, m, cv::COLOR_RGB2BGR);
  } else if (img.format == PixelFormat::kMono16) {
    m = cv::Mat(img.height, img.width, CV_16UC1, copy.data()).clone();
  } else {
    m = cv::Mat(img.height, img.width, CV_8UC1, copy.data()).clone();
  }
  std::vector<uint8_t> buf;
  MUGEN_CHECK(cv::imencode(".png", m, buf), where, "PNG encoding failed");
  return std::string(buf.begin(), buf.end());
}

Image decodePlatePng(const std::vector<uint8_t>& bytes, const TakeCamera& c, const std::string& where) {
  cv::Mat m8 = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
  MUGEN_CHECK(!m8.empty(), where, "not a readable PNG");
  MUGEN_CHECK(m8.cols == c.width && m8.rows == c.height, where,
              "plate is " << m8.cols << "x" << m8.rows << ", the camera " << c.width << "x" << c.height);
  cv::Mat conv;
  if (c.format == PixelFormat::kRgb8) {
    MUGEN_CHECK(m8.type() == CV_8UC3, where, "plate is not 8-bit colour");
    cv::cvtColor(m8, conv, cv::COLOR_BGR2RGB);
  } else if (c.format == PixelFormat::kMono16) {
    MUGEN_CHECK(m8.type() == CV_16UC1, where, "plate is not 16-bit grey");
    conv = m8;
  } else {
    MUGEN_CHECK(m8.type() == CV_8UC1, where, "plate is not 8-bit grey");
    conv = m8;
  }
  return imageFromMat(conv, c.format);
}

}  // namespace mugen::take_detail
