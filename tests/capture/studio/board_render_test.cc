// The studio's board renderer: exact edges (a pixel's grey level is the covered share of it),
// and the same picture whatever the thread count.
#include "capture/studio/board_render.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include "tests/support/cameras.h"

namespace mugen::studio {
namespace {

Camera pinhole() { return test::pinholeCamera("cam", 320, 240, 300, 300, 159.5, 119.5); }

Image black(const Camera& c) {
  Image img;
  img.width = c.width;
  img.height = c.height;
  img.data.assign(img.expectedSize(), 0);
  return img;
}

TEST(BoardRender, EdgePixelsAreTheCoveredShare) {
  // Face-on, 1 m ahead, axis-aligned: a board point (x, y) lands at pixel
  // (cx + 300 (x + tx), cy + 300 (y + ty)). Put the board's left margin edge through the middle
  // of pixel column 100.
  const Camera cam = pinhole();
  const calib::BoardSpec b = calib::parseBoardSpec("checker:5x4:0.05:margin=0.05");
  Eigen::Isometry3d wb = Eigen::Isometry3d::Identity();
  const double left = b.extent().min().x();  // -0.1
  wb.translation() = Eigen::Vector3d((100 - cam.cx) / 300 - left, -0.05, 1.0);
  Image img = black(cam);
  BoardLook look;
  look.ambient = 1.0;  // flat light: white = 255 * 0.84
  BoardRenderer(cam).draw(b, wb, img, 16, look);
  const int row = 120;
  auto at = [&](int x) { return static_cast<int>(img.data[(row * cam.width + x) * 3]); };
  const int white = static_cast<int>(std::lround(255 * look.white));
  EXPECT_EQ(at(99), 0);
  EXPECT_NEAR(at(100), white / 2, 2);  // half covered
  EXPECT_EQ(at(101), white);           // the margin
}

TEST(BoardRender, SamePictureWithAnyThreadCount) {
  Camera cam = pinhole();
  cam.distortion = {-0.05, 0.01, 0.001, 0, 0};
  const calib::BoardSpec b = calib::parseBoardSpec("checker:5x4:0.05");
  Eigen::Isometry3d wb = Eigen::Isometry3d::Identity();
  wb.linear() = Eigen::AngleAxisd(0.5, Eigen::Vector3d(1, 2, 0.3).normalized()).toRotationMatrix();
  wb.translation() = Eigen::Vector3d(-0.1, -0.05, 0.8);
  auto render = [&] {
    Image img = black(cam);
    BoardRenderer(cam).draw(b, wb, img);
    addSensorNoise(img, 2.0, 42);
    return img.data;
  };
  std::vector<uint8_t> one;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one = render();
  }
  EXPECT_EQ(render(), one);
}

}  // namespace
}  // namespace mugen::studio
