#include "preprocess/link/match.h"

#include "core/error.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "tests/preprocess/link/stick_figure.h"

namespace mugen::link {
namespace {

using test::Motion;
using test::StickParams;

constexpr double kDeg = std::numbers::pi / 180;

TEST(LinkMatch, ResampledCountFollowsEq6) {
  EXPECT_EQ(resampledCount(10, 4), 4);  // ceil(2.5) + 1
  EXPECT_EQ(resampledCount(8, 4), 3);
  EXPECT_EQ(resampledCount(1, 4), 2);
  EXPECT_THROW(resampledCount(10, 0), Error);
}

TEST(LinkMatch, ResamplingKeepsEndsAndSpacing) {
  std::vector<Eigen::Vector3f> line;
  for (int i = 0; i <= 10; ++i) line.emplace_back(i * 0.1f, 0, i < 5 ? 0.f : (i - 5) * 0.1f);
  const auto r = resamplePolyline(line, 6);
  ASSERT_EQ(r.size(), 6u);
  EXPECT_EQ(r.front(), line.front());
  EXPECT_EQ(r.back(), line.back());
  double arc = 0;
  for (size_t i = 1; i < line.size(); ++i) arc += (line[i] - line[i - 1]).norm();
  for (size_t i = 1; i < r.size(); ++i) EXPECT_LE((r[i] - r[i - 1]).norm(), arc / 5 + 1e-5);
}

TEST(LinkMatch, IdenticalSkeletonsCostZero) {
  StickParams p;
  p.motion = Motion::kWalk;
  const Skeleton s = test::stickFigure(p, 0.4);
  const SkeletonMatch m = matchSkeletons(s, s, MatchParams{});
  ASSERT_TRUE(m.matched);
  EXPECT_NEAR(m.cost, 0, 1e-4);
  EXPECT_NEAR(m.yaw, 0, 1e-3);
  EXPECT_LT(m.translation.norm(), 1e-4);
}

// A skeleton turned about the vertical by theta (and moved) matches its original with the
// alignment that undoes exactly that: p_source = R_z(yaw) p_target + translation.
TEST(LinkMatch, RotationAboutVerticalIsRecovered) {
  for (const Motion motion : {Motion::kIdle, Motion::kWalk, Motion::kWave, Motion::kJump, Motion::kCrouch}) {
    StickParams p;
    p.motion = motion;
    p.noise = 0.003;
    const Skeleton a = test::stickFigure(p, 0.7);
    for (const double theta_deg : {-150.0, -37.0, 12.5, 90.0, 171.0}) {
      Skeleton b = test::turned(a, theta_deg * kDeg, Eigen::Vector3f(0.3f, -0.2f, 0));
      for (auto& part : b.parts)
        for (auto& pt : part.points) pt += Eigen::Vector3f(1.5f, 0.7f, 0);
      const SkeletonMatch ab = matchSkeletons(a, b, MatchParams{});
      const SkeletonMatch ba = matchSkeletons(b, a, MatchParams{});
      ASSERT_TRUE(ab.matched);
      // b = R(theta) a, so a = R(-theta) b: the target b is turned by -theta into a.
      EXPECT_NEAR(std::remainder(ab.yaw + theta_deg * kDeg, 2 * std::numbers::pi), 0, 1 * kDeg)
          << test::motionName(motion) << " theta " << theta_deg;
      EXPECT_NEAR(std::remainder(ba.yaw - theta_deg * kDeg, 2 * std::numbers::pi), 0, 1 * kDeg)
          << test::motionName(motion) << " theta " << theta_deg;
      EXPECT_LT(ab.meanCost(), 2e-3) << test::motionName(motion) << " theta " << theta_deg;
      // The alignment maps b's points onto a's.
      const Eigen::Vector3d q = b.parts[3].points.back().cast<double>();
      const double c = std::cos(ab.yaw), s = std::sin(ab.yaw);
      const Eigen::Vector3d mapped = Eigen::Vector3d(c * q.x() - s * q.y(), s * q.x() + c * q.y(), q.z()) + ab.translation;
      EXPECT_LT((mapped - a.parts[3].points.back().cast<double>()).norm(), 0.02);
    }
  }
}

// Both half-turn basins searched on purpose: started from the wrong one (half a turn off), the
// near basin stays there and the opposite one finds the true turn, each the best of its half of
// the circle (no worse than a 1-degree brute force over that half).
TEST(LinkMatch, BothHalfTurnBasinsAreSearched) {
  StickParams p;
  p.motion = Motion::kIdle;
  p.noise = 0.002;
  const MatchParams mp;
  const MatchSkeleton a = prepareForMatch(test::stickFigure(p, 0.7), mp);
  for (const double theta_deg : {0.0, 90.0, 180.0, -63.0}) {
    const MatchSkeleton b = prepareForMatch(test::turned(test::stickFigure(p, 0.7), theta_deg * kDeg), mp);
    const double truth = -theta_deg * kDeg;
    const HalfTurnBasins wrong = matchHalfTurnBasins(a, b, truth + std::numbers::pi + 0.2, mp);
    ASSERT_TRUE(wrong.near.matched && wrong.opposite.matched);
    EXPECT_NEAR(std::remainder(wrong.opposite.yaw - truth, 2 * std::numbers::pi), 0, 1 * kDeg) << theta_deg;
    EXPECT_GT(std::abs(std::remainder(wrong.near.yaw - truth, 2 * std::numbers::pi)), 90 * kDeg) << theta_deg;
    EXPECT_LT(wrong.opposite.cost, wrong.near.cost) << theta_deg;
    // Each basin's value is the least of its half of the circle.
    for (const auto* m : {&wrong.near, &wrong.opposite}) {
      double least = 1e30;
      for (int k = -90; k <= 90; ++k) least = std::min(least, costAtYaw(a, b, m->yaw + k * kDeg));
      EXPECT_LE(m->cost, least * 1.0005 + 1e-6) << theta_deg;
    }
    const HalfTurnBasins right = matchHalfTurnBasins(a, b, truth, mp);
    EXPECT_NEAR(std::remainder(right.near.yaw - truth, 2 * std::numbers::pi), 0, 1 * kDeg) << theta_deg;
  }
  const Skeleton bad;
  EXPECT_FALSE(matchHalfTurnBasins(a, prepareForMatch(bad, mp), 0, mp).near.matched);
}

TEST(LinkMatch, RefinedSearchIsNoWorseThanBruteForce) {
  StickParams p;
  p.motion = Motion::kWalk;
  StickParams q = p;
  q.motion = Motion::kWave;
  q.yaw = 0.8;
  const MatchParams mp;
  for (int f = 0; f < 6; ++f) {
    const MatchSkeleton a = prepareForMatch(test::stickFigure(p, f * 0.2), mp);
    const MatchSkeleton b = prepareForMatch(test::stickFigure(q, f * 0.13), mp);
    const SkeletonMatch fast = matchSkeletons(a, b, mp);
    const SkeletonMatch brute = matchSkeletonsBruteForce(a, b, 1 * kDeg);
    EXPECT_LE(fast.cost, brute.cost * 1.0005 + 1e-6) << "frame " << f;
  }
}

TEST(LinkMatch, DifferentPartCountsOrInvalidNeverMatch) {
  StickParams p;
  const Skeleton a = test::stickFigure(p, 0);
  Skeleton fewer = a;
  fewer.parts.pop_back();
  EXPECT_FALSE(matchSkeletons(a, fewer, MatchParams{}).matched);
  EXPECT_FALSE(matchSkeletons(fewer, a, MatchParams{}).matched);
  Skeleton failed = a;
  failed.valid = false;
  EXPECT_FALSE(matchSkeletons(a, failed, MatchParams{}).matched);
  EXPECT_FALSE(matchSkeletons(Skeleton{}, Skeleton{}, MatchParams{}).matched);
}

TEST(LinkMatch, CylinderBoundNeverExceedsTheCost) {
  const MatchParams mp;
  StickParams p, q;
  p.motion = Motion::kJump;
  q.motion = Motion::kCrouch;
  q.noise = 0.004;
  CylinderBound cb;
  for (int f = 0; f < 8; ++f) {
    const MatchSkeleton a = prepareForMatch(test::stickFigure(p, f * 0.11), mp);
    const MatchSkeleton b = prepareForMatch(test::stickFigure(q, f * 0.17), mp);
    cb.build(b);
    const double lb = cb.bound(CylinderBound::locate(a));
    const SkeletonMatch m = matchSkeletons(a, b, mp);
    EXPECT_LE(lb, m.cost + 1e-6);
    for (int k = 0; k < 36; ++k) EXPECT_LE(lb, costAtYaw(a, b, k * 10 * kDeg) + 1e-6);
    EXPECT_GT(lb, 0.2 * m.cost) << "the bound should be of some use";
  }
}

TEST(LinkMatch, PartCorrespondenceFollowsShapeNotOrder) {
  StickParams p;
  p.motion = Motion::kWave;
  const Skeleton a = test::stickFigure(p, 0.3);
  Skeleton b = test::turned(a, 0.5);
  std::swap(b.parts[2], b.parts[3]);  // arms listed the other way round
  std::swap(b.parts[0], b.parts[5]);
  const SkeletonMatch m = matchSkeletons(a, b, MatchParams{});
  const auto corr = correspondParts(a, b, m);
  EXPECT_EQ(corr, (std::vector<int>{5, 1, 3, 2, 4, 0}));
  const ResampledPair rp = resamplePair(a, b, m, 4);
  for (size_t k = 0; k < rp.parts_source.size(); ++k) {
    ASSERT_EQ(rp.parts_source[k].size(), rp.parts_target[k].size());
    EXPECT_EQ(static_cast<int>(rp.parts_source[k].size()), resampledCount(a.parts[k].points.size(), 4));
    for (size_t i = 0; i < rp.parts_source[k].size(); ++i)
      EXPECT_LT((rp.parts_source[k][i] - rp.parts_target[k][i]).norm(), 0.01);
  }
}

}  // namespace
}  // namespace mugen::link
