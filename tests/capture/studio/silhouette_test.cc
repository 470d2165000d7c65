#include "tests/capture/studio/silhouette.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>
#include "tests/support/cameras.h"

namespace mugen::test {

cv::Mat projectMeshMask(const Mesh& mesh, const Camera& cam) {
  cv::Mat mask = cv::Mat::zeros(cam.height, cam.width, CV_8UC1);
  std::vector<Eigen::Vector2d> px(mesh.positions.size());
  std::vector<char> ok(mesh.positions.size());
  for (size_t i = 0; i < px.size(); ++i)
    ok[i] = cam.project(mesh.positions[i].cast<double>(), &px[i]);
  for (const Triangle& t : mesh.triangles) {
    if (!ok[t[0]] || !ok[t[1]] || !ok[t[2]]) continue;
    const Eigen::Vector2d a = px[t[0]], b = px[t[1]], c = px[t[2]];
    const double area = (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
    if (area == 0) continue;
    const double s = area > 0 ? 1 : -1;
    const int x0 = std::max(0, static_cast<int>(std::ceil(std::min({a.x(), b.x(), c.x()}))));
    const int x1 = std::min(cam.width - 1, static_cast<int>(std::floor(std::max({a.x(), b.x(), c.x()}))));
    const int y0 = std::max(0, static_cast<int>(std::ceil(std::min({a.y(), b.y(), c.y()}))));
    const int y1 = std::min(cam.height - 1, static_cast<int>(std::floor(std::max({a.y(), b.y(), c.y()}))));
    auto edge = [s](const Eigen::Vector2d& p, const Eigen::Vector2d& q, double x, double y) {
      return s * ((q.x() - p.x()) * (y - p.y()) - (q.y() - p.y()) * (x - p.x()));
    };
    for (int y = y0; y <= y1; ++y) {
      uint8_t* row = mask.ptr<uint8_t>(y);
      for (int x = x0; x <= x1; ++x)
        if (edge(a, b, x, y) >= 0 && edge(b, c, x, y) >= 0 && edge(c, a, x, y) >= 0) row[x] = 255;
    }
  }
  return mask;
}

namespace {

TEST(StudioSilhouette, RasterisesPixelCentres) {
  const Camera cam = test::pinholeCamera("t", 20, 20, 10, 10, 9.5, 9.5);
  // A square from pixel centre 2.5 to 7.5 (both axes) at depth 1: centres 3..7 inside, 5x5.
  Mesh m;
  auto at = [&](double u, double v) {
    return Eigen::Vector3f((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0f);
  };
  m.positions = {at(2.5, 2.5), at(7.5, 2.5), at(7.5, 7.5), at(2.5, 7.5)};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  const cv::Mat mask = projectMeshMask(m, cam);
  EXPECT_EQ(cv::countNonZero(mask), 25);
  EXPECT_EQ(mask.at<uint8_t>(3, 3), 255);
  EXPECT_EQ(mask.at<uint8_t>(2, 2), 0);
  EXPECT_DOUBLE_EQ(maskIoU(mask, mask), 1.0);
}

}  // namespace
}  // namespace mugen::test
