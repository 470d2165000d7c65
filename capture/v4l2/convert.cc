#include "capture/v4l2/convert.h"

#include <linux/videodev2.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace mugen::capture::v4l2 {

namespace {

// YUYV 4:2:2 (Y0 U Y1 V per pixel pair), BT.601 studio range as UVC cameras send it. OpenCV's
// conversion is within one level of the exact BT.601 formula over the legal range (Y 16..235, U
// and V 16..240) and decodes the footroom under Y 16 as black (tests/capture/v4l2_convert_test.cc).
Image yuyv(const uint8_t* d, size_t size, int w, int h, const std::string& where) {
  MUGEN_CHECK(w % 2 == 0, where, "YUYV needs an even width, got " << w);
  const size_t need = static_cast<size_t>(w) * h * 2;
  MUGEN_CHECK(size >= need, where, "YUYV buffer has " << size << " bytes, " << w << "x" << h << " needs " << need);
  Image out{w, h, PixelFormat::kRgb8, std::vector<uint8_t>(static_cast<size_t>(w) * h * 3)};
  const cv::Mat src(h, w, CV_8UC2, const_cast<uint8_t*>(d));
  cv::Mat rgb(h, w, CV_8UC3, out.data.data());
  cv::cvtColor(src, rgb, cv::COLOR_YUV2RGB_YUYV);
  return out;
}

Image mjpeg(const uint8_t* d, size_t size, int w, int h, const std::string& where) {
  MUGEN_CHECK(size >= 4 && d[0] == 0xFF && d[1] == 0xD8, where, "MJPEG frame does not start with a JPEG SOI marker");
  const cv::Mat buf(1, static_cast<int>(size), CV_8UC1, const_cast<uint8_t*>(d));
  cv::Mat bgr;
  try {
    bgr = cv::imdecode(buf, cv::IMREAD_COLOR);
  } catch (const cv::Exception& e) {
    throw Error(where, std::string("MJPEG frame cannot be decoded: ") + e.what());
  }
  MUGEN_CHECK(!bgr.empty(), where, "MJPEG frame cannot be decoded (" << size << " bytes)");
  MUGEN_CHECK(bgr.cols == w && bgr.rows == h, where,
              "MJPEG frame is " << bgr.cols << "x" << bgr.rows << ", negotiated " << w << "x" << h);
  Image out{w, h, PixelFormat::kRgb8, std::vector<uint8_t>(static_cast<size_t>(w) * h * 3)};
  cv::Mat rgb(h, w, CV_8UC3, out.data.data());
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return out;
}

}  // namespace

Image toRgb(WireFormat format, const uint8_t* data, size_t size, int width, int height,
            const std::string& where) {
  MUGEN_CHECK(width > 0 && height > 0, where, "invalid frame size " << width << "x" << height);
  MUGEN_CHECK(data || size == 0, where, "no frame data");
  return format == WireFormat::kYuyv ? yuyv(data, size, width, height, where)
                                     : mjpeg(data, size, width, height, where);
}

double hostTime(uint32_t flags, int64_t sec, int64_t usec, double now) {
  if ((flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) != V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC || (sec == 0 && usec == 0))
    return now;
  const double t = static_cast<double>(sec) + 1e-6 * static_cast<double>(usec);
  return t <= now && t >= now - 1.0 ? t : now;
}

}  // namespace mugen::capture::v4l2
