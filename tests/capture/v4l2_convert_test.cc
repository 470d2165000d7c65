// The V4L2 conversion path fed recorded buffers: a real photograph encoded the way UVC cameras
// send it (YUYV 4:2:2 studio range; MJPEG, also without Huffman tables as many UVC cameras do).
#include <gtest/gtest.h>

#include <linux/videodev2.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "capture/config/studio_config.h"
#include "capture/v4l2/convert.h"
#include "capture/v4l2/v4l2_camera.h"
#include "core/error.h"
#include "tests/support/test_support.h"

using namespace mugen;
using namespace mugen::capture;

namespace {

cv::Mat testPicture() {
  const std::string path = test::sharedData("middlebury/dinoSparseRing/dinoSR0001.png");
  cv::Mat bgr = cv::imread(path, cv::IMREAD_COLOR);
  if (bgr.empty()) {  // no shared data: a colour gradient with edges still exercises the path
    bgr = cv::Mat(480, 640, CV_8UC3);
    for (int y = 0; y < bgr.rows; ++y)
      for (int x = 0; x < bgr.cols; ++x)
        bgr.at<cv::Vec3b>(y, x) = {static_cast<uint8_t>(x / 3), static_cast<uint8_t>(y / 2),
                                   static_cast<uint8_t>((x / 40 + y / 40) % 2 ? 220 : 30)};
  }
  return bgr;
}

// RGB -> YUYV as a UVC camera's encoder does (BT.601, Y 16..235, chroma 16..240, chroma
// averaged over the pixel pair).
std::vector<uint8_t> encodeYuyv(const cv::Mat& bgr) {
  std::vector<uint8_t> out(static_cast<size_t>(bgr.cols) * bgr.rows * 2);
  size_t o = 0;
  for (int y = 0; y < bgr.rows; ++y)
    for (int x = 0; x < bgr.cols; x += 2) {
      double u = 0, v = 0, yy[2];
      for (int k = 0; k < 2; ++k) {
        const auto p = bgr.at<cv::Vec3b>(y, x + k);
        const double r = p[2], g = p[1], b = p[0];
        yy[k] = 16 + 0.257 * r + 0.504 * g + 0.098 * b;
        u += (128 - 0.148 * r - 0.291 * g + 0.439 * b) / 2;
        v += (128 + 0.439 * r - 0.368 * g - 0.071 * b) / 2;
      }
      out[o++] = static_cast<uint8_t>(std::lround(yy[0]));
      out[o++] = static_cast<uint8_t>(std::lround(u));
      out[o++] = static_cast<uint8_t>(std::lround(yy[1]));
      out[o++] = static_cast<uint8_t>(std::lround(v));
    }
  return out;
}

// Mean absolute difference per channel, and the worst pixel, against the BGR original.
void compare(const Image& rgb, const cv::Mat& bgr, double* mean, int* worst) {
  double sum = 0;
  *worst = 0;
  for (int y = 0; y < bgr.rows; ++y)
    for (int x = 0; x < bgr.cols; ++x) {
      const auto p = bgr.at<cv::Vec3b>(y, x);
      const uint8_t* q = &rgb.data[(static_cast<size_t>(y) * bgr.cols + x) * 3];
      for (int c = 0; c < 3; ++c) {
        const int d = std::abs(int(q[c]) - int(p[2 - c]));
        sum += d;
        *worst = std::max(*worst, d);
      }
    }
  *mean = sum / (3.0 * bgr.rows * bgr.cols);
}

std::vector<uint8_t> stripHuffmanTables(const std::vector<uint8_t>& jpeg) {
  std::vector<uint8_t> out(jpeg.begin(), jpeg.begin() + 2);
  size_t i = 2;
  while (i + 4 <= jpeg.size() && jpeg[i] == 0xFF) {
    const uint8_t marker = jpeg[i + 1];
    const size_t len = (jpeg[i + 2] << 8) | jpeg[i + 3];
    if (marker == 0xDA) break;  // start of scan: the rest is entropy-coded data
    if (marker != 0xC4) out.insert(out.end(), jpeg.begin() + i, jpeg.begin() + i + 2 + len);
    i += 2 + len;
  }
  out.insert(out.end(), jpeg.begin() + i, jpeg.end());
  return out;
}

}  // namespace

TEST(V4l2Convert, YuyvDecodesToTheOriginalColours) {
  const cv::Mat bgr = testPicture();
  const auto yuyv = encodeYuyv(bgr);
  const Image rgb = v4l2::toRgb(v4l2::WireFormat::kYuyv, yuyv.data(), yuyv.size(), bgr.cols, bgr.rows, "test");
  ASSERT_EQ(rgb.width, bgr.cols);
  ASSERT_EQ(rgb.format, PixelFormat::kRgb8);
  double mean;
  int worst;
  compare(rgb, bgr, &mean, &worst);
  EXPECT_LT(mean, 2.0);  // chroma is shared by pixel pairs: edges lose a little colour
  // A flat grey pair decodes exactly (within rounding).
  const uint8_t grey[4] = {126, 128, 126, 128};
  const Image g = v4l2::toRgb(v4l2::WireFormat::kYuyv, grey, 4, 2, 1, "test");
  for (uint8_t c : g.data) EXPECT_NEAR(c, 128, 1);
}

// Every legal (Y, U, V) (studio range: Y 16..235, U and V 16..240, in steps of 3) decodes within
// one level of the BT.601 formula; the footroom under Y 16 decodes as Y 16 (black).
TEST(V4l2Convert, YuyvFollowsBt601StudioRange) {
  std::vector<uint8_t> yuyv;
  std::vector<std::array<int, 3>> yuv;
  for (int y = 0; y <= 235; y += 3)
    for (int u = 16; u <= 240; u += 3)
      for (int v = 16; v <= 240; v += 3) {
        yuv.push_back({y, u, v});
        yuyv.insert(yuyv.end(), {uint8_t(y), uint8_t(u), uint8_t(y), uint8_t(v)});
      }
  const int pairs = static_cast<int>(yuv.size());
  const Image rgb = v4l2::toRgb(v4l2::WireFormat::kYuyv, yuyv.data(), yuyv.size(), 2, pairs, "test");
  int worst = 0;
  for (int i = 0; i < pairs; ++i) {
    const double y = 1.164383 * (std::max(yuv[i][0], 16) - 16), u = yuv[i][1] - 128.0, v = yuv[i][2] - 128.0;
    const double want[3] = {y + 1.596027 * v, y - 0.391762 * u - 0.812968 * v, y + 2.017232 * u};
    for (int k = 0; k < 2; ++k)
      for (int c = 0; c < 3; ++c) {
        const int exact = static_cast<int>(std::lround(std::clamp(want[c], 0.0, 255.0)));
        worst = std::max(worst, std::abs(int(rgb.data[(2 * size_t(i) + k) * 3 + c]) - exact));
      }
  }
  EXPECT_LE(worst, 1);
}

TEST(V4l2Convert, MjpegDecodesWithAndWithoutHuffmanTables) {
  const cv::Mat bgr = testPicture();
  std::vector<uint8_t> jpeg;
  ASSERT_TRUE(cv::imencode(".jpg", bgr, jpeg, {cv::IMWRITE_JPEG_QUALITY, 95}));
  double mean;
  int worst;
  const Image rgb = v4l2::toRgb(v4l2::WireFormat::kMjpeg, jpeg.data(), jpeg.size(), bgr.cols, bgr.rows, "test");
  compare(rgb, bgr, &mean, &worst);
  EXPECT_LT(mean, 3.0);
  const auto bare = stripHuffmanTables(jpeg);
  ASSERT_LT(bare.size(), jpeg.size());
  const Image rgb2 = v4l2::toRgb(v4l2::WireFormat::kMjpeg, bare.data(), bare.size(), bgr.cols, bgr.rows, "test");
  EXPECT_EQ(rgb2.data, rgb.data);  // the standard tables are what the encoder used
}

TEST(V4l2Convert, BadBuffersGiveClearErrors) {
  const std::vector<uint8_t> shortbuf(100, 0);
  try {
    v4l2::toRgb(v4l2::WireFormat::kYuyv, shortbuf.data(), shortbuf.size(), 640, 480, "camera web (/dev/video0), frame 7");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("frame 7"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("614400"), std::string::npos) << e.what();
  }
  std::vector<uint8_t> junk(5000, 0x55);
  junk[0] = 0xFF;
  junk[1] = 0xD8;
  EXPECT_THROW(v4l2::toRgb(v4l2::WireFormat::kMjpeg, junk.data(), junk.size(), 64, 48, "x"), Error);
  const cv::Mat bgr = testPicture();
  std::vector<uint8_t> jpeg;
  cv::imencode(".jpg", bgr, jpeg);
  try {
    v4l2::toRgb(v4l2::WireFormat::kMjpeg, jpeg.data(), jpeg.size(), 320, 240, "cam");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("negotiated 320x240"), std::string::npos) << e.what();
  }
}

TEST(V4l2Camera, MissingDeviceIsAClearError) {
  CameraConfig c;
  c.name = "webcam";
  c.backend = "v4l2";
  c.device = "/dev/video-mugen-absent";
  c.pixel_format = PixelFormat::kRgb8;
  try {
    openV4l2Camera(c, 30);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.where(), "camera webcam (/dev/video-mugen-absent)");
    EXPECT_NE(e.why().find("no such device"), std::string::npos) << e.what();
  }
  c.device = "/dev/null";
  try {
    openV4l2Camera(c, 30);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(e.why().find("not a V4L2 device"), std::string::npos) << e.what();
  }
}

// A buffer's capture time: the driver's monotonic stamp, not the moment the grab thread got to
// it (a thread descheduled 20 ms would make software sync read the frame as 20 ms late).
TEST(V4l2HostTime, UsesTheDriversMonotonicStampAndFallsBackWhenItCannot) {
  const double now = 1234.5;
  // Monotonic, 20 ms before the dequeue: the driver's stamp.
  EXPECT_DOUBLE_EQ(v4l2::hostTime(V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | V4L2_BUF_FLAG_DONE, 1234, 480000, now),
                   1234.48);
  // Another clock (unknown, or copied from the output side): the dequeue time.
  EXPECT_DOUBLE_EQ(v4l2::hostTime(V4L2_BUF_FLAG_TIMESTAMP_UNKNOWN, 1234, 480000, now), now);
  EXPECT_DOUBLE_EQ(v4l2::hostTime(V4L2_BUF_FLAG_TIMESTAMP_COPY, 1234, 480000, now), now);
  // Garbage from a driver: zero, in the future, or far in the past.
  EXPECT_DOUBLE_EQ(v4l2::hostTime(V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC, 0, 0, now), now);
  EXPECT_DOUBLE_EQ(v4l2::hostTime(V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC, 1235, 0, now), now);
  EXPECT_DOUBLE_EQ(v4l2::hostTime(V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC, 1200, 0, now), now);
}
