#include "preprocess/transition/half_turn.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <numbers>

#include "core/error.h"

namespace mugen::transition {
namespace {

// A box-shaped "body" 0.4 x 0.2 x 1.7 m with a "nose" in front (+X) and a coloured front face: a
// half turn about the vertical swaps front and back, which the geometry and the colours tell.
Mesh figure(double nose) {
  Mesh m;
  const int n = 24;
  for (int iz = 0; iz <= n; ++iz)
    for (int iy = 0; iy <= n; ++iy)
      for (int side = 0; side < 2; ++side) {
        const float x = side ? 0.1f : -0.1f, y = -0.2f + 0.4f * iy / n, z = 1.7f * iz / n;
        const bool on_nose = side && iz > n - 4 && std::abs(y) < 0.05f;
        m.positions.emplace_back(on_nose ? x + static_cast<float>(nose) : x, y, z);
        m.colors.push_back(side ? Rgb{224, 176, 146} : Rgb{110, 46, 28});
      }
  m.triangles.push_back({0, 1, 2});
  return m;
}

TEST(TransitionHalfTurn, TheTrueAlignmentIsNearerThanHalfARoundFromIt) {
  const Mesh a = figure(0.04);
  // b is a turned by 90 degrees and moved: p_b = R(90) p_a + (1, 2, 0); the alignment that maps
  // b back is yaw -90 with translation R(-90) (-(1, 2, 0)).
  Mesh b = a;
  const Eigen::AngleAxisf turn(static_cast<float>(std::numbers::pi / 2), Eigen::Vector3f::UnitZ());
  for (auto& p : b.positions) p = turn * p + Eigen::Vector3f(1, 2, 0);
  const double yaw = -std::numbers::pi / 2;
  const Eigen::Vector3d tr = -(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::Vector3d(1, 2, 0));
  const SurfaceDistance right = surfaceDistance(a, b, yaw, tr);
  EXPECT_LT(right.score, 1e-5);
  EXPECT_LT(right.chroma, 1e-6);
  // Half a turn off (about the body's vertical axis through the origin in a's frame).
  const Eigen::Vector3d tr_wrong = Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitZ()) * tr;
  const SurfaceDistance wrong = surfaceDistance(a, b, yaw + std::numbers::pi, tr_wrong);
  EXPECT_GT(wrong.chroma, 0.05);
  EXPECT_GT(wrong.score, right.score + 0.005);
  // Without colours the geometry alone (the nose) still tells.
  Mesh grey_a = a, grey_b = b;
  grey_a.colors.clear();
  grey_b.colors.clear();
  EXPECT_GT(surfaceDistance(grey_a, grey_b, yaw + std::numbers::pi, tr_wrong).geometry_m,
            surfaceDistance(grey_a, grey_b, yaw, tr).geometry_m + 1e-4);
  EXPECT_THROW(surfaceDistance(Mesh{}, b, 0, tr), Error);
}

}  // namespace
}  // namespace mugen::transition
