// Branches that are not limbs (hair, a bag) are pruned to the human's five ends, and a frame
// whose limbs are fused with the body is flagged, on the capsule mannequin at 1 cm voxels.
#include <gtest/gtest.h>

#include <Eigen/Core>

#include <nlohmann/json.hpp>

#include "preprocess/skeleton/skeleton_from_volume.h"
#include "preprocess/skeleton/skeleton_graph.h"
#include "tests/preprocess/skeleton/shapes.h"

namespace mugen::skeleton {
namespace {

constexpr double kVoxel = 0.01;

void capsule(VoxelVolume& v, Eigen::Vector3d a, Eigen::Vector3d b, double r) {
  test::drawCapsule(v, (a - v.world_origin) / kVoxel, (b - v.world_origin) / kVoxel, r / kVoxel);
}

std::vector<Eigen::Vector3f> ends(const Skeleton& s) {
  std::vector<Eigen::Vector3f> out;
  for (const auto& n : s.nodes)
    if (n.kind == SkeletonNode::Kind::kEndpoint) out.push_back(n.position);
  return out;
}

// Whether some end lies within `tol` metres of q.
bool endNear(const Skeleton& s, const Eigen::Vector3f& q, float tol) {
  for (const auto& p : ends(s))
    if ((p - q).norm() < tol) return true;
  return false;
}

// The mannequin's five extremities (shapes.h): head top, hands, toes.
void expectTheBodysEnds(const Skeleton& s) {
  EXPECT_EQ(ends(s).size(), 5u);
  EXPECT_EQ(s.parts.size(), 6u);
  EXPECT_TRUE(endNear(s, {0, 0.01f, 1.75f}, 0.08f)) << "no head end";
  for (float side : {-1.f, 1.f}) {
    EXPECT_TRUE(endNear(s, {side * 0.64f, 0.14f, 0.97f}, 0.08f)) << "no hand end " << side;
    EXPECT_TRUE(endNear(s, {side * 0.14f, 0.18f, 0.035f}, 0.10f)) << "no foot end " << side;
  }
}

// A coat's tail hanging behind the legs from the back of the hips to below the knees: a branch
// longer than the short-limb rule's five radii of the hips, so only the count of a human's ends
// tells it from a limb.
TEST(SkeletonExtraEnds, ACoatsTailIsPrunedToTheBodysFiveEnds) {
  VoxelVolume v = test::mannequin(kVoxel);
  capsule(v, {0, 0.10, 1.02}, {0, 0.24, 0.42}, 0.035);
  const ThinResult thinned = thinForSkeleton(v, {}, "synthetic");
  GraphOptions unpruned;
  unpruned.max_ends = 0;
  const Skeleton before = buildSkeleton(thinned, unpruned);
  EXPECT_EQ(ends(before).size(), 6u) << "the tail does not survive the other rules";
  EXPECT_TRUE(endNear(before, {0, 0.24f, 0.42f}, 0.1f)) << "no end at the tail";
  GraphStats stats;
  const Skeleton after = buildSkeleton(thinned, GraphOptions{}, &stats);
  expectTheBodysEnds(after);
  EXPECT_EQ(stats.pruned_extra_ends, 1);
  EXPECT_FALSE(stats.fused);
  EXPECT_FALSE(endNear(after, {0, 0.24f, 0.42f}, 0.1f)) << "the tail survived";
}

// Whether the frame is flagged fused with `options`.
bool fused(const VoxelVolume& v, const SkeletonOptions& options = {}) {
  SkeletonStats stats;
  skeletonFromVolume(v, options, &stats, "synthetic");
  return stats.graph.fused;
}

TEST(SkeletonExtraEnds, TheBareMannequinIsNotFused) {
  SkeletonStats stats;
  const Skeleton s = skeletonFromVolume(test::mannequin(kVoxel), {}, &stats, "synthetic");
  expectTheBodysEnds(s);
  EXPECT_FALSE(stats.graph.fused);
  EXPECT_EQ(toJson(stats).at("fused"), false);
}

// A long skirt, from the hips to the ankles and wider than both legs: the legs are one block, the
// skeleton has one end below the hips, and the frame says so.
TEST(SkeletonExtraEnds, LegsJoinedByALongSkirtAreFlaggedFused) {
  VoxelVolume v = test::mannequin(kVoxel);
  capsule(v, {0, 0.02, 0.95}, {0, 0.02, 0.20}, 0.20);
  SkeletonStats stats;
  const Skeleton s = skeletonFromVolume(v, {}, &stats, "synthetic");
  EXPECT_LT(ends(s).size(), 5u);
  EXPECT_TRUE(stats.graph.fused);
  EXPECT_EQ(toJson(stats).at("fused"), true);
  SkeletonOptions never;
  never.graph.fused_below_ends = 0;
  EXPECT_FALSE(fused(v, never));
  EXPECT_FALSE(fused(v, SkeletonOptions::faithful()));
}

// Arms hanging against the torso, all of them inside one block (a hull where no camera sees
// between arms and body), on a figure standing with its legs apart.
TEST(SkeletonExtraEnds, ArmsFusedWithTheTorsoAreFlaggedFused) {
  const Eigen::Vector3d lo(-0.45, -0.4, 0.0);
  VoxelVolume v(91, 81, 186, kVoxel, lo);
  capsule(v, {0, 0, 0.95}, {0, 0, 1.35}, 0.14);     // trunk
  capsule(v, {0, 0, 1.42}, {0, 0, 1.56}, 0.05);     // neck
  capsule(v, {0, 0, 1.62}, {0, 0, 1.70}, 0.09);     // head
  capsule(v, {-0.2, 0, 1.42}, {0.2, 0, 1.42}, 0.06);  // shoulders
  for (double side : {-1.0, 1.0}) {
    capsule(v, {side * 0.2, 0, 1.42}, {side * 0.26, 0, 1.15}, 0.05);  // upper arm
    capsule(v, {side * 0.26, 0, 1.15}, {side * 0.31, 0, 0.85}, 0.04);  // forearm
    capsule(v, {side * 0.09, 0, 0.95}, {side * 0.09, 0, 0.08}, 0.07);  // leg
  }
  EXPECT_EQ(ends(skeletonFromVolume(v, {}, nullptr, "synthetic")).size(), 5u);
  EXPECT_FALSE(fused(v));
  capsule(v, {0, 0, 0.92}, {0, 0, 1.36}, 0.34);  // the block around arms and trunk
  EXPECT_LT(ends(skeletonFromVolume(v, {}, nullptr, "synthetic")).size(), 5u);
  EXPECT_TRUE(fused(v));
}

}  // namespace
}  // namespace mugen::skeleton
