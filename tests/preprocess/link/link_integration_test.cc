// The match kernels on real skeletons: the built-in actor's own closed mesh, voxelised and
// thinned by the project's skeleton code. The linking bar on the actor's five motions is checked
// on the whole camera pipeline (PipelineIntegration); the voxelised proxy that chose the default
// threshold is tests/bench/link_actor_bench.cc.
#include <gtest/gtest.h>

#include <numbers>
#include <utility>
#include <vector>

#include "capture/studio/builtin_actor.h"
#include "preprocess/link/match.h"
#include "preprocess/skeleton/skeleton_from_volume.h"
#include "tests/support/voxelise.h"

namespace mugen::link {
namespace {

using test::voxelise;

// The fast evaluations (four source points per pass, the coarse pass's bail checked every four
// points) against the plain one-point-at-a-time definition, on real skeletons: the built-in
// actor's mesh voxelised and thinned by the project's skeleton code. Same float operations in
// the same order, so the sums must be identical, not just close.
TEST(LinkMatchActor, FastEvaluationEqualsTheReference) {
  const auto actor = studio::makeBuiltinActor(studio::ActorPlacement{});
  const MatchParams mp;
  std::vector<MatchSkeleton> s;
  const std::pair<const char*, double> poses[] = {{"walk", 0.2}, {"wave", 0.5}, {"crouch", 0.9}, {"jump", 0.4}};
  for (const auto& [motion, t] : poses) {
    s.push_back(prepareForMatch(skeleton::skeletonFromVolume(voxelise(actor->pose(motion, t).mesh, 0.015)), mp));
    ASSERT_TRUE(s.back().valid) << motion;
    ASSERT_GT(s.back().size, 20) << motion;
  }
  constexpr double kDeg = std::numbers::pi / 180;
  for (const auto& a : s)
    for (const auto& b : s) {
      for (int k = 0; k < 72; ++k) {
        const double yaw = (k * 5 + 0.37) * kDeg;
        const double ref = costAtYawReference(a, b, yaw);
        EXPECT_EQ(costAtYaw(a, b, yaw), ref) << "yaw " << yaw;
        // A bail stops the sum above the bail, and never below the reference's full sum.
        const double bail = 0.5 * ref;
        const double stopped = costAtYaw(a, b, yaw, bail);
        EXPECT_GT(stopped, bail);
        EXPECT_LE(stopped, ref);
      }
      if (!matchable(a, b)) continue;
      const SkeletonMatch m = matchSkeletons(a, b, mp);
      ASSERT_TRUE(m.matched);
      // The reported yaw is wrapped into (-pi, pi], so its sine and cosine round differently.
      EXPECT_NEAR(m.cost, costAtYawReference(a, b, m.yaw), 1e-6 * m.cost);
      EXPECT_LE(m.cost, matchSkeletonsBruteForce(a, b, 1 * kDeg).cost * 1.0005 + 1e-6);
    }
}

}  // namespace
}  // namespace mugen::link
