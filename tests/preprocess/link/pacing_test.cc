#include "preprocess/link/pacing.h"

#include <gtest/gtest.h>

#include <numbers>

#include "core/error.h"
#include "tests/preprocess/link/stick_figure.h"

namespace mugen::link {
namespace {

using test::Motion;
using test::StickParams;

TEST(LinkPacing, FramesFollowTheDistanceBetweenTheBounds) {
  PacingOptions o;
  o.min_frames = 4;
  o.max_frames = 16;
  o.pop = 1.0;
  // 1.5 D / (f + 1) <= pop * v: D = 0.2 m at 0.03 m per frame needs 10 steps, 9 in-betweens.
  EXPECT_EQ(transitionFrames(0.2, 0.03, o), 9);
  EXPECT_EQ(transitionFrames(0.0, 0.03, o), 4);   // the least
  EXPECT_EQ(transitionFrames(5.0, 0.03, o), 16);  // the most
  EXPECT_EQ(transitionFrames(-1, 0.03, o), 16);   // cannot be paired: the most
  EXPECT_LE(transitionFrames(0.1, 0.03, o), transitionFrames(0.2, 0.03, o));
  o.pop = 0.5;  // a gentler design doubles the steps
  EXPECT_EQ(transitionFrames(0.2, 0.03, o), 16);
  o.min_frames = 8;
  o.max_frames = 6;
  EXPECT_THROW(transitionFrames(0.2, 0.03, o), Error);
}

TEST(LinkPacing, TravelAndClipSpeedAreMeasuredOnTheSkeletons) {
  StickParams p;
  p.motion = Motion::kWalk;
  const Skeleton a = test::stickFigure(p, 0.3);
  EXPECT_NEAR(poseTravel(a, a, 0, Eigen::Vector3d::Zero(), 4), 0, 1e-6);
  // The same pose turned and moved, aligned back: no travel.
  const Skeleton b = test::turned(a, 0.5);
  EXPECT_LT(poseTravel(a, b, -0.5, Eigen::Vector3d::Zero(), 4), 1e-4);
  // Unaligned, the points away from the vertical through the origin move.
  EXPECT_GT(poseTravel(a, b, 0, Eigen::Vector3d::Zero(), 4), 0.03);
  Skeleton other = a;
  other.parts.pop_back();
  EXPECT_LT(poseTravel(a, other, 0, Eigen::Vector3d::Zero(), 4), 0);
  // A still clip does not move; a walk moves, and faster when played faster.
  StickParams still = p;
  still.amplitude = 0;
  still.motion = Motion::kIdle;
  EXPECT_LT(clipPointSpeedQuantile({test::stickClip("still", still, 20)}, 0.99, 4), 1e-3);
  const double walk = clipPointSpeedQuantile({test::stickClip("walk", p, 30)}, 0.99, 4);
  StickParams fast = p;
  fast.tempo = 2;
  const double faster = clipPointSpeedQuantile({test::stickClip("fast", fast, 30)}, 0.99, 4);
  EXPECT_GT(walk, 0.005);
  EXPECT_GT(faster, 1.5 * walk);
}

}  // namespace
}  // namespace mugen::link
