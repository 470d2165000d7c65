// Keyframe sampling (LINEAR, STEP, CUBICSPLINE, clamping, slerp) and linear blend skinning.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "capture/studio/animation.h"
#include "capture/studio/skinning.h"

namespace mugen::studio {
namespace {

TEST(KeyframeTrack, LinearStepAndClamp) {
  KeyframeTrack tr;
  tr.width = 1;
  tr.times = {1, 2, 4};
  tr.values = {10, 20, 0};
  EXPECT_DOUBLE_EQ(sampleTrack(tr, 1.5)[0], 15);
  EXPECT_DOUBLE_EQ(sampleTrack(tr, 3)[0], 10);
  EXPECT_DOUBLE_EQ(sampleTrack(tr, 0)[0], 10);   // before the first key: held
  EXPECT_DOUBLE_EQ(sampleTrack(tr, 9)[0], 0);    // after the last: held
  tr.interpolation = Interpolation::kStep;
  EXPECT_DOUBLE_EQ(sampleTrack(tr, 1.99)[0], 10);
  EXPECT_DOUBLE_EQ(sampleTrack(tr, 2.5)[0], 20);
  EXPECT_DOUBLE_EQ(sampleTrack(tr, 5)[0], 0);
}

TEST(KeyframeTrack, CubicSplinePassesThroughKeys) {
  KeyframeTrack tr;
  tr.width = 1;
  tr.interpolation = Interpolation::kCubicSpline;
  tr.times = {0, 1};
  tr.values = {0, 0, 0, /**/ 0, 1, 0};  // (in, value, out) per key, flat tangents
  EXPECT_DOUBLE_EQ(sampleTrack(tr, 0)[0], 0);
  EXPECT_DOUBLE_EQ(sampleTrack(tr, 1)[0], 1);
  EXPECT_DOUBLE_EQ(sampleTrack(tr, 0.5)[0], 0.5);  // smoothstep's midpoint
}

TEST(KeyframeTrack, RotationSlerpsTheShorterWay) {
  KeyframeTrack tr;
  tr.width = 4;
  tr.times = {0, 1};
  const Eigen::Quaterniond a(Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitZ()));
  const Eigen::Quaterniond b(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()));
  // b stored negated: the same rotation; interpolation must still pass 0.3 rad, not go around.
  tr.values = {a.x(), a.y(), a.z(), a.w(), -b.x(), -b.y(), -b.z(), -b.w()};
  const Eigen::Quaterniond mid = sampleRotation(tr, 0.5);
  EXPECT_NEAR(Eigen::AngleAxisd(mid).angle(), 0.3, 1e-9);
  EXPECT_NEAR(std::abs(Eigen::AngleAxisd(mid).axis().z()), 1.0, 1e-9);
}

TEST(KeyframeTrack, LoopTimeWraps) {
  EXPECT_DOUBLE_EQ(loopTime(2.5, 1.0), 0.5);
  EXPECT_DOUBLE_EQ(loopTime(-0.25, 1.0), 0.75);
  EXPECT_DOUBLE_EQ(loopTime(3.0, 0.0), 0.0);
}

TEST(Skinning, BlendsJointsAndIgnoresNothingElse) {
  std::vector<Eigen::Vector3f> pos = {{1, 0, 0}};
  std::vector<Eigen::Vector3f> nrm = {{0, 1, 0}};
  SkinBinding bind;
  bind.joints = {{0, 1, 0, 0}};
  bind.weights = {Eigen::Vector4f(0.5f, 0.5f, 0, 0)};
  Eigen::Matrix4d up = Eigen::Matrix4d::Identity();
  up(2, 3) = 2;  // joint 1 lifted by 2
  std::vector<Eigen::Matrix4d> joints = {Eigen::Matrix4d::Identity(), up};
  std::vector<Eigen::Vector3f> out_p, out_n;
  skinLinearBlend(pos, nrm, bind, joints, Eigen::Matrix4d::Identity(), &out_p, &out_n);
  ASSERT_EQ(out_p.size(), 1u);
  EXPECT_NEAR((out_p[0] - Eigen::Vector3f(1, 0, 1)).norm(), 0, 1e-6);
  EXPECT_NEAR((out_n[0] - Eigen::Vector3f(0, 1, 0)).norm(), 0, 1e-6);
  // Weights that do not sum to one are renormalised.
  bind.weights = {Eigen::Vector4f(1, 1, 0, 0)};
  out_p.clear();
  skinLinearBlend(pos, {}, bind, joints, Eigen::Matrix4d::Identity(), &out_p, nullptr);
  EXPECT_NEAR((out_p[0] - Eigen::Vector3f(1, 0, 1)).norm(), 0, 1e-6);
}

}  // namespace
}  // namespace mugen::studio
