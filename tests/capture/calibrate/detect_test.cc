// Board detection on boards the studio's board renderer draws: sub-pixel accuracy against the
// exact projection, the spec's corner order whichever way up the board is, and the rejections.
#include "capture/calibrate/detect.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "capture/studio/board_render.h"
#include "tests/support/cameras.h"

namespace mugen::calib {
namespace {

Camera lensCamera(int w = 1024, int h = 768) {
  Camera c = test::pinholeCamera("cam", w, h, 0.866 * w, 0.866 * w, (w - 1) / 2.0 + 3, (h - 1) / 2.0 - 2);
  c.distortion = {-0.045, 0.012, 0, 0, 0};
  return c;
}

Image grey(const Camera& c, uint8_t v = 118) {
  Image img;
  img.width = c.width;
  img.height = c.height;
  img.data.assign(img.expectedSize(), v);
  return img;
}

// The board `dist` metres ahead, centred on pixel (u, v) of the image, tilted and rolled.
Eigen::Isometry3d boardAhead(const Camera& cam, const BoardSpec& b, double u, double v,
                             double dist, double tilt_x, double tilt_y, double roll) {
  const Eigen::Vector2d n = cam.undistort({(u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy});
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = (Eigen::AngleAxisd(tilt_x, Eigen::Vector3d::UnitX()) *
                Eigen::AngleAxisd(tilt_y, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()))
                   .toRotationMatrix();
  const Eigen::Vector3d centre((b.cols - 1) * b.square_m / 2, (b.rows - 1) * b.square_m / 2, 0);
  t.translation() = Eigen::Vector3d(n.x(), n.y(), 1).normalized() * dist - t.linear() * centre;
  return t;  // the camera sits at the world origin
}

struct Accuracy {
  double rms = 0, max = 0;
};
Accuracy compare(const Camera& cam, const BoardSpec& b, const Eigen::Isometry3d& wb,
                 const Detection& d) {
  Accuracy a;
  for (int i = 0; i < b.cornerCount(); ++i) {
    const double e = (cam.project(wb * b.corner(i)) - d.corners[i]).norm();
    a.rms += e * e;
    a.max = std::max(a.max, e);
  }
  a.rms = std::sqrt(a.rms / b.cornerCount());
  return a;
}

TEST(BoardDetect, SubPixelCornersInSpecOrderAnyWayUp) {
  const Camera cam = lensCamera();
  const BoardSpec b = parseBoardSpec("checker:9x6:0.1");
  studio::BoardRenderer renderer(cam);
  const double rolls[] = {0.1, M_PI / 2 + 0.2, M_PI - 0.15, -M_PI / 2 - 0.3};
  for (DetectMethod m : {DetectMethod::kClassic, DetectMethod::kSectorBased})
    for (double roll : rolls) {
      // The sector-based detector is slow: one orientation (turned half way) is enough for it.
      if (m == DetectMethod::kSectorBased && roll != rolls[2]) continue;
      const Eigen::Isometry3d wb = boardAhead(cam, b, 600, 360, 1.9, 0.35, -0.3, roll);
      Image img = grey(cam);
      renderer.draw(b, wb, img);
      studio::addSensorNoise(img, 1.0, 11);
      const Detection d = detectBoard(img, b, {.method = m});
      ASSERT_TRUE(d.ok()) << d.reason << " roll " << roll;
      const Accuracy a = compare(cam, b, wb, d);
      std::printf("method %d roll %+.2f: corner error RMS %.4f px, max %.4f px, edge width %.2f px\n",
                  static_cast<int>(m), roll, a.rms, a.max, d.edge_width_px);
      // Noise of 1 grey level: cornerSubPix lands within ~0.05 px, the SB detector ~0.1 px.
      const bool classic = m == DetectMethod::kClassic;
      EXPECT_LT(a.rms, classic ? 0.08 : 0.16) << "roll " << roll;
      EXPECT_LT(a.max, classic ? 0.2 : 0.4) << "roll " << roll;
    }
}

TEST(BoardDetect, RejectsNoBoardBlurryPartialAndLargerBoard) {
  const Camera cam = lensCamera(640, 480);
  const BoardSpec b = parseBoardSpec("checker:9x6:0.1");
  studio::BoardRenderer renderer(cam);
  {
    const Detection d = detectBoard(grey(cam), b);
    EXPECT_EQ(d.status, DetectStatus::kNoBoard);
  }
  const Eigen::Isometry3d wb = boardAhead(cam, b, 320, 240, 1.6, 0.2, 0.1, 0.05);
  Image sharp = grey(cam);
  renderer.draw(b, wb, sharp);
  ASSERT_TRUE(detectBoard(sharp, b).ok());
  {
    Image blurry = sharp;
    cv::Mat m(blurry.height, blurry.width, CV_8UC3, blurry.data.data());
    cv::GaussianBlur(m.clone(), m, cv::Size(0, 0), 3.5);
    const Detection d = detectBoard(blurry, b);
    EXPECT_FALSE(d.ok());
    if (!d.corners.empty()) {
      EXPECT_EQ(d.status, DetectStatus::kBlurry) << d.reason;
    }
  }
  {
    // Slid towards the left border until the outer squares leave the picture.
    Image cut = grey(cam);
    renderer.draw(b, boardAhead(cam, b, 150, 240, 1.6, 0.0, 0.0, 0.0), cut);
    const Detection d = detectBoard(cut, b);
    EXPECT_FALSE(d.ok());
    if (!d.corners.empty()) {
      EXPECT_EQ(d.status, DetectStatus::kPartial) << d.reason;
    }
  }
  {
    const BoardSpec smaller = parseBoardSpec("checker:7x4:0.1");
    const Detection d = detectBoard(sharp, smaller);
    EXPECT_FALSE(d.ok());
    if (!d.corners.empty()) {
      EXPECT_EQ(d.status, DetectStatus::kLargerBoard) << d.reason;
    }
    std::printf("9x6 board read with a 7x4 spec: %s (%s)\n", detectStatusName(d.status),
                d.reason.c_str());
  }
}

}  // namespace
}  // namespace mugen::calib
