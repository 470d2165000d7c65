#include "preprocess/skeleton/skeleton_graph.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <limits>

#include "core/error.h"
#include "preprocess/skeleton/distance.h"
#include "preprocess/skeleton/morphology.h"
#include "preprocess/skeleton/skeleton_from_volume.h"
#include "preprocess/skeleton/thin.h"
#include "preprocess/skeleton/volume_vdb.h"
#include "tests/preprocess/skeleton/shapes.h"

namespace mugen::skeleton {
namespace {

using test::drawBall;
using test::drawCapsule;
using test::drawTorus;

int countKind(const Skeleton& s, SkeletonNode::Kind k) {
  int n = 0;
  for (const auto& node : s.nodes) n += node.kind == k;
  return n;
}
int endpoints(const Skeleton& s) { return countKind(s, SkeletonNode::Kind::kEndpoint); }
int junctions(const Skeleton& s) { return countKind(s, SkeletonNode::Kind::kJunction); }

// Parts are non-empty and start and end at their nodes.
void expectConsistent(const Skeleton& s) {
  for (const auto& p : s.parts) {
    ASSERT_GE(p.points.size(), 2u);
    ASSERT_GE(p.start_node, 0);
    ASSERT_LT(p.start_node, int(s.nodes.size()));
    ASSERT_GE(p.end_node, 0);
    ASSERT_LT(p.end_node, int(s.nodes.size()));
    EXPECT_LT((p.points.front() - s.nodes[p.start_node].position).norm(), 1e-5);
    EXPECT_LT((p.points.back() - s.nodes[p.end_node].position).norm(), 1e-5);
  }
}

Skeleton skeletonOf(const VoxelVolume& v, SkeletonStats* stats = nullptr) {
  return skeletonFromVolume(v, SkeletonOptions::faithful(), stats, "synthetic");
}

TEST(SkeletonGraph, TorusIsOneLoopWithoutEndpoints) {
  VoxelVolume v(64, 64, 20, 0.005);
  drawTorus(v, {32, 32, 10}, 22, 6);
  const Skeleton s = skeletonOf(v);
  expectConsistent(s);
  EXPECT_EQ(endpoints(s), 0);
  EXPECT_EQ(skeletonLoops(s), 1);
  EXPECT_EQ(skeletonComponents(s), 1);
  EXPECT_EQ(s.parts.size(), 1u);
}

TEST(SkeletonGraph, SolidWithCavityIsOneComponent) {
  VoxelVolume v(40, 40, 40, 0.005);
  drawBall(v, {20, 20, 20}, 16);
  drawBall(v, {20, 20, 20}, 6, 0);
  const Skeleton s = skeletonOf(v);
  expectConsistent(s);
  EXPECT_EQ(skeletonComponents(s), 1);
  EXPECT_EQ(skeletonLoops(s), 0);
}

// A binary tree of tubes: trunk, two branches, four twigs: 4 leaf tips + the root = 5 endpoints.
VoxelVolume tubeTree() {
  VoxelVolume v(120, 40, 130, 0.005);
  const Eigen::Vector3d root(60, 20, 5), fork(60, 20, 45);
  drawCapsule(v, root, fork, 6);
  for (int side : {-1, 1}) {
    const Eigen::Vector3d fork2(60 + side * 28, 20, 80);
    drawCapsule(v, fork, fork2, 5);
    for (int twig : {-1, 1}) drawCapsule(v, fork2, Eigen::Vector3d(60 + side * 28 + twig * 18, 20, 122), 4);
  }
  return v;
}

TEST(SkeletonGraph, BranchingTubeTreeHasItsEndpointsAndJunctions) {
  SkeletonStats stats;
  const Skeleton s = skeletonOf(tubeTree(), &stats);
  expectConsistent(s);
  EXPECT_EQ(endpoints(s), 5);
  EXPECT_EQ(junctions(s), 3);
  EXPECT_EQ(s.parts.size(), 7u);
  EXPECT_EQ(skeletonLoops(s), 0);
  EXPECT_EQ(skeletonComponents(s), 1);
  EXPECT_EQ(stats.parts, 7);
  // Part order: every part starts at its end nearer the centroid of all points.
  Eigen::Vector3d g(0, 0, 0);
  size_t n = 0;
  for (const auto& p : s.parts)
    for (const auto& q : p.points) g += q.cast<double>(), ++n;
  const Eigen::Vector3f c = (g / double(n)).cast<float>();
  for (const auto& p : s.parts)
    EXPECT_LE((p.points.front() - c).norm(), (p.points.back() - c).norm());
}

TEST(SkeletonGraph, TwoBodiesAreTwoComponents) {
  VoxelVolume v(60, 30, 60, 0.005);
  drawCapsule(v, {10, 15, 10}, {10, 15, 50}, 5);
  drawCapsule(v, {40, 15, 10}, {50, 15, 50}, 6);
  const Skeleton s = skeletonOf(v);
  expectConsistent(s);
  EXPECT_EQ(skeletonComponents(s), 2);
  EXPECT_EQ(endpoints(s), 4);
  EXPECT_EQ(s.parts.size(), 2u);
}

TEST(SkeletonGraph, ShortSpursArePrunedLongBranchesKept) {
  VoxelVolume v(40, 40, 100, 0.005);
  drawCapsule(v, {20, 20, 10}, {20, 20, 90}, 8);
  // A bump on the side: its spur is shorter than the tube's thickness there.
  drawBall(v, {28, 20, 50}, 4);
  SkeletonStats stats;
  const Skeleton bumpy = skeletonOf(v, &stats);
  EXPECT_EQ(endpoints(bumpy), 2);
  EXPECT_EQ(bumpy.parts.size(), 1u);
  // A real branch, several thicknesses long, stays.
  drawCapsule(v, {20, 20, 50}, {38, 20, 60}, 4);
  VoxelVolume wide(70, 40, 100, 0.005);
  drawCapsule(wide, {20, 20, 10}, {20, 20, 90}, 8);
  drawCapsule(wide, {20, 20, 50}, {62, 20, 70}, 4);
  const Skeleton branched = skeletonOf(wide);
  EXPECT_EQ(endpoints(branched), 3);
  EXPECT_EQ(branched.parts.size(), 3u);
}

TEST(SkeletonGraph, SmallGhostComponentsAreDropped) {
  VoxelVolume v(60, 30, 60, 0.005);
  drawCapsule(v, {10, 15, 10}, {10, 15, 50}, 6);
  drawBall(v, {45, 15, 30}, 2);  // a carving ghost: far below 2 % of the body
  SkeletonStats stats;
  const Skeleton s = skeletonOf(v, &stats);
  EXPECT_EQ(skeletonComponents(s), 1);
  EXPECT_GT(stats.dropped_voxels, 0u);
}

// A tunnel through a thick tube (a hole in one camera's silhouette carves one): faithful() keeps
// its loop, the performer defaults cut it, leaving the tube's one curve.
TEST(SkeletonGraph, PerformerDefaultsCutATunnel) {
  VoxelVolume v(40, 40, 100, 0.01);
  drawCapsule(v, {20, 20, 10}, {20, 20, 90}, 9);
  drawCapsule(v, {0, 20, 50}, {40, 20, 50}, 2, 0);
  EXPECT_EQ(skeletonLoops(skeletonOf(v)), 1);
  SkeletonStats stats;
  const Skeleton s = skeletonFromVolume(v, {}, &stats, "synthetic");
  expectConsistent(s);
  EXPECT_EQ(skeletonLoops(s), 0);
  EXPECT_EQ(skeletonComponents(s), 1);
  EXPECT_EQ(endpoints(s), 2);
  EXPECT_EQ(s.parts.size(), 1u);
  EXPECT_GE(stats.graph.broken_loops, 1);
}

// An arm whose hand touches the hip through a thin bridge (a hull fuses them where no camera
// sees between): kept as a loop by faithful(), cut at the bridge by the performer defaults, so
// the arm keeps its hand end.
TEST(SkeletonGraph, PerformerDefaultsCutALoopAtItsThinnestPart) {
  VoxelVolume v(70, 30, 110, 0.01);
  drawCapsule(v, {20, 15, 10}, {20, 15, 100}, 9);  // trunk, 9 cm
  drawCapsule(v, {20, 15, 65}, {48, 15, 60}, 4);   // upper arm
  drawCapsule(v, {48, 15, 60}, {50, 15, 12}, 4);   // lower arm down to the hand
  drawCapsule(v, {49, 15, 28}, {26, 15, 28}, 1.5);  // the bridge to the hip
  const Skeleton kept = skeletonOf(v);
  EXPECT_EQ(skeletonLoops(kept), 1);
  SkeletonOptions performer;
  performer.open_radius = 0;  // the bridge would not survive the opening; this is the graph's cut
  SkeletonStats stats;
  const Skeleton cut = skeletonFromVolume(v, performer, &stats, "synthetic");
  expectConsistent(cut);
  EXPECT_EQ(skeletonLoops(cut), 0);
  EXPECT_EQ(skeletonComponents(cut), 1);
  EXPECT_EQ(stats.graph.broken_loops, 1);
  EXPECT_EQ(endpoints(cut), 3);  // trunk's two ends and the hand

  bool hand = false;
  for (const auto& n : cut.nodes)
    hand |= n.kind == SkeletonNode::Kind::kEndpoint && n.position.z() < 0.22f &&
            n.position.x() > 0.45f;
  EXPECT_TRUE(hand) << "the arm lost its hand end";
}

// A figure whose hanging arms are fused with the chest over their top third (a hull fills the
// armpit where no camera sees between arm and chest), at 1 cm voxels (metres below).
VoxelVolume fusedArmFigure() {
  const Eigen::Vector3d lo(-0.45, -0.2, 0.0);
  VoxelVolume v(91, 41, 186, 0.01, lo);
  auto cap = [&](Eigen::Vector3d a, Eigen::Vector3d b, double r) {
    drawCapsule(v, (a - lo) / 0.01, (b - lo) / 0.01, r / 0.01);
  };
  cap({0, 0, 0.95}, {0, 0, 1.35}, 0.14);    // trunk
  cap({0, 0, 1.42}, {0, 0, 1.56}, 0.05);    // neck
  cap({0, 0, 1.62}, {0, 0, 1.70}, 0.09);    // head
  cap({-0.2, 0, 1.42}, {0.2, 0, 1.42}, 0.06);  // shoulders
  for (int side : {-1, 1}) {
    const Eigen::Vector3d shoulder(side * 0.2, 0, 1.42), elbow(side * 0.26, 0, 1.15),
        hand(side * 0.31, 0, 0.85);
    cap(shoulder, elbow, 0.05);
    cap(elbow, hand, 0.04);
    cap({side * 0.09, 0, 0.95}, {side * 0.09, 0, 0.08}, 0.07);  // leg
    // The filled armpit: everything between the chest's middle and the upper arm's axis from
    // a third of the way down the upper arm up to the shoulder.
    for (int k = 0; k < v.dims[2]; ++k)
      for (int j = 0; j < v.dims[1]; ++j)
        for (int i = 0; i < v.dims[0]; ++i) {
          const Eigen::Vector3d p = lo + 0.01 * Eigen::Vector3d(i, j, k);
          if (p.z() < 1.28 || p.z() > 1.42 || std::abs(p.y()) > 0.07) continue;
          const double axis_x = 0.2 + 0.06 * (1.42 - p.z()) / 0.27;
          if (side * p.x() >= 0 && side * p.x() <= axis_x) v.set(i, j, k, 1);
        }
  }
  return v;
}

// The closest the part with an end at a hand (beyond x = 0.25 m on `side`, below the hips)
// gets to `q`; infinity without such a part.
float armPartDistance(const Skeleton& s, int side, const Eigen::Vector3f& q) {
  float best = std::numeric_limits<float>::infinity();
  auto atHand = [&](int node) {
    const auto& p = s.nodes[node].position;
    return s.nodes[node].kind == SkeletonNode::Kind::kEndpoint && side * p.x() > 0.25f &&
           p.z() < 0.95f;
  };
  for (const auto& part : s.parts) {
    if (!atHand(part.start_node) && !atHand(part.end_node)) continue;
    for (const auto& p : part.points) best = std::min(best, (p - q).norm());
  }
  return best;
}

// The thinning's curve leaves such an arm where the fusion starts and cuts straight to the
// chest; the performer defaults continue it up the arm to its shoulder, keeping the six parts.
TEST(SkeletonGraph, FusedArmIsContinuedUpToItsShoulder) {
  const ThinResult thinned = thinForSkeleton(fusedArmFigure(), {}, "synthetic");
  GraphOptions cut_short;
  cut_short.continue_limbs = false;
  const Skeleton before = buildSkeleton(thinned, cut_short);
  GraphStats stats;
  const Skeleton after = buildSkeleton(thinned, GraphOptions{}, &stats);
  expectConsistent(after);
  EXPECT_EQ(before.parts.size(), 6u);
  EXPECT_EQ(after.parts.size(), 6u);
  EXPECT_EQ(endpoints(after), 5);
  EXPECT_EQ(stats.continued_limbs, 2);
  for (int side : {-1, 1}) {
    const Eigen::Vector3f shoulder(side * 0.2f, 0, 1.42f);
    const float cut = armPartDistance(before, side, shoulder);
    ASSERT_TRUE(std::isfinite(cut)) << "no arm part on side " << side;
    EXPECT_GT(cut, 0.05f) << "the figure's arm is not fused";
    EXPECT_LT(armPartDistance(after, side, shoulder), 0.025f) << "side " << side;
  }
}

// Standing legs whose feet are capsules from the heel, well behind the ankle, to the toe, at
// 1 cm voxels (metres): the thinning forks each foot at the ankle into a heel and a toe spur.
VoxelVolume heeledFigure() {
  const Eigen::Vector3d lo(-0.3, -0.2, 0.0);
  VoxelVolume v(61, 41, 176, 0.01, lo);
  auto cap = [&](Eigen::Vector3d a, Eigen::Vector3d b, double r) {
    drawCapsule(v, (a - lo) / 0.01, (b - lo) / 0.01, r / 0.01);
  };
  cap({0, 0, 0.9}, {0, 0, 1.4}, 0.13);       // trunk
  cap({0, 0, 1.45}, {0, 0, 1.65}, 0.08);     // neck and head
  for (int side : {-1, 1}) {
    cap({side * 0.09, 0, 0.95}, {side * 0.09, 0, 0.1}, 0.055);                // leg
    cap({side * 0.09, -0.13, 0.045}, {side * 0.09, 0.17, 0.045}, 0.04);       // heel to toe
  }
  return v;
}

// A foot has one end: the performer defaults prune the heel's spur and keep the toe's.
TEST(SkeletonGraph, AFootKeepsOneEnd) {
  const ThinResult thinned = thinForSkeleton(heeledFigure(), {}, "synthetic");
  GraphOptions forked;
  forked.one_end_per_foot = false;
  const Skeleton before = buildSkeleton(thinned, forked);
  const Skeleton after = buildSkeleton(thinned, GraphOptions{});
  expectConsistent(after);
  EXPECT_EQ(endpoints(before), 5) << "the feet do not fork: the test no longer tests";
  EXPECT_EQ(endpoints(after), 3);  // the head and two toes
  for (const auto& n : after.nodes)
    if (n.kind == SkeletonNode::Kind::kEndpoint && n.position.z() < 0.2f) {
      EXPECT_GT(n.position.y(), 0.08f) << "a foot's end is not at its toe";
    }
}

// A leg folded as in a squat, at 1 cm voxels (metres below): the foot, the shin up and forward
// to the knee, the thigh back over it to the hip (a turn of 128°), a trunk up from the hip, and
// the calf pressed against the thigh behind the knee, so that the fold is one block. Its
// skeleton is drawn as the studio hulls' thinning leaves it (docs/skeletons.md, "Folded joints"):
// along the shin to 6 cm short of the knee, then straight across the fold to the thigh's axis
// 10 cm behind the knee, missing the knee by 5 cm.
ThinResult foldedLeg() {
  const Eigen::Vector3d lo(-0.2, -0.15, 0.0);
  VoxelVolume body(71, 31, 116, 0.01, lo), curve = body;
  auto cap = [&](Eigen::Vector3d a, Eigen::Vector3d b, double r) {
    drawCapsule(body, (a - lo) / 0.01, (b - lo) / 0.01, r / 0.01);
  };
  const Eigen::Vector3d toe(0.15, 0, 0.05), ankle(0.03, 0, 0.1), knee(0.35, 0, 0.3),
      hip(0, 0, 0.45), top(0, 0, 1.0);
  cap(toe, ankle, 0.04);
  cap(ankle, knee, 0.055);
  cap(knee, hip, 0.065);
  cap(hip, top + Eigen::Vector3d(0, 0, 0.05), 0.1);
  cap(knee, {0.2, 0, 0.3}, 0.08);
  const Eigen::Vector3d front = knee - 0.06 * (knee - ankle).normalized();
  const Eigen::Vector3d behind = knee + 0.10 * (hip - knee).normalized();
  const std::vector<Eigen::Vector3d> path{toe, ankle, front, behind, hip, top};
  for (size_t k = 0; k + 1 < path.size(); ++k)
    for (double t = 0; t <= 1; t += 0.002) {
      const Eigen::Vector3d g = (path[k] + t * (path[k + 1] - path[k]) - lo) / 0.01;
      curve.set(int(std::lround(g.x())), int(std::lround(g.y())), int(std::lround(g.z())), 1);
    }
  ThinOptions keep_tips;
  keep_tips.min_tip_radius_voxels = 0;
  ThinResult t = thin(curve, keep_tips, "folded leg curve");  // one voxel thick, both tips kept
  // The body's distances, on the same box.
  const VoxelVolume box = padded(body, 1);
  EXPECT_EQ(box.dims, t.skeleton.dims);
  t.squared_distance = squaredDistanceTransform(box);
  return t;
}

float nearestPointDistance(const Skeleton& s, const Eigen::Vector3f& q) {
  float best = std::numeric_limits<float>::infinity();
  for (const auto& part : s.parts)
    for (const auto& p : part.points) best = std::min(best, (p - q).norm());
  return best;
}

// The performer defaults put the folded knee back at the corner where the shin's and the thigh's
// lines meet; the ankle (its foot's piece ends at the toe) and the hip (its trunk's piece ends at
// the top) keep their curve.
TEST(SkeletonGraph, FoldedKneeIsSharpenedToItsCorner) {
  const ThinResult thinned = foldedLeg();
  if (HasFailure()) return;
  GraphOptions rounded;
  rounded.sharpen_corners = false;
  const Skeleton before = buildSkeleton(thinned, rounded);
  GraphStats stats;
  const Skeleton after = buildSkeleton(thinned, GraphOptions{}, &stats);
  expectConsistent(after);
  EXPECT_EQ(after.parts.size(), before.parts.size());
  EXPECT_EQ(endpoints(after), 2);
  EXPECT_EQ(stats.sharpened_corners, 1);
  const Eigen::Vector3f knee(0.35f, 0, 0.3f), ankle(0.03f, 0, 0.1f), hip(0, 0, 0.45f);
  EXPECT_GT(nearestPointDistance(before, knee), 0.04f) << "the drawn curve does not miss the knee";
  // The corner is the knee; the smoothing passes round it by 2 cm.
  EXPECT_LT(nearestPointDistance(after, knee), 0.025f);
  std::printf("knee: %.1f cm from the skeleton, sharpened %.1f cm\n",
              100 * nearestPointDistance(before, knee), 100 * nearestPointDistance(after, knee));
  EXPECT_NEAR(nearestPointDistance(after, ankle), nearestPointDistance(before, ankle), 1e-6f);
  EXPECT_NEAR(nearestPointDistance(after, hip), nearestPointDistance(before, hip), 1e-6f);
  // The same fold opened to a right angle is a joint's bend, not a fold: left alone.
  GraphOptions strict;
  strict.corner_min_turn_deg = 130;
  GraphStats strict_stats;
  buildSkeleton(thinned, strict, &strict_stats);
  EXPECT_EQ(strict_stats.sharpened_corners, 0) << "the fold turns by less than 130 degrees";
}

// A hull grows flaps and folds where few cameras see between limbs (between the thighs and the
// belly in a crouch, behind the knees in a squat); their spurs are as long, relative to the
// body's radius at their junction, as the head. The performer defaults keep such a short spur
// only where it ends at the top of the body (the head) or at its bottom (a foot): the flap goes,
// the head stays.
TEST(SkeletonGraph, ShortSpurEndingLowIsPrunedTheHeadKept) {
  VoxelVolume v = fusedArmFigure();
  const Eigen::Vector3d lo = v.world_origin;
  // A flap hanging back from the hips, between the legs' height and the hands'.
  drawCapsule(v, (Eigen::Vector3d(0, 0.08, 0.98) - lo) / 0.01,
              (Eigen::Vector3d(0, 0.17, 0.70) - lo) / 0.01, 0.035 / 0.01);
  const ThinResult thinned = thinForSkeleton(v, {}, "synthetic");
  GraphOptions length_only;
  length_only.short_limb_ratio = 0;
  length_only.max_ends = 0;  // which would prune the flap too, as the sixth end
  const Skeleton before = buildSkeleton(thinned, length_only);
  const Skeleton after = buildSkeleton(thinned, GraphOptions{});
  expectConsistent(after);
  EXPECT_EQ(endpoints(before), 6) << "the flap is not long enough to survive the spur ratio";
  EXPECT_EQ(endpoints(after), 5);
  EXPECT_EQ(after.parts.size(), 6u);
  bool head = false, flap = false;
  for (const auto& n : after.nodes) {
    if (n.kind != SkeletonNode::Kind::kEndpoint) continue;
    head |= n.position.z() > 1.6f;
    flap |= n.position.y() > 0.1f && n.position.z() > 0.6f && n.position.z() < 0.9f;
  }
  EXPECT_TRUE(head) << "the head was pruned";
  EXPECT_FALSE(flap) << "the flap survived";
}

// The opening against its definition, by brute force: a voxel is core when every voxel within
// the radius (Euclidean, on the lattice; beyond the box is outside) is inside, and stays when a
// core voxel lies within the radius. Random blobs touching the box's faces, several radii, and
// the half-radius opening written beside.
TEST(SkeletonMorphology, OpeningEqualsItsDefinition) {
  uint32_t seed = 777;
  auto rnd = [&] { return (seed = seed * 1664525u + 1013904223u) >> 8; };
  VoxelVolume v(22, 19, 25, 0.01);
  for (int b = 0; b < 14; ++b)
    drawBall(v, {double(rnd() % 22), double(rnd() % 19), double(rnd() % 25)}, 1.5 + (rnd() % 40) / 10.0);
  auto reference = [](const VoxelVolume& in, double radius) {
    const double r2 = radius * radius;
    const int reach = int(std::ceil(radius));
    VoxelVolume core = in, out = in;
    bool any = false;
    for (int k = 0; k < in.dims[2]; ++k)
      for (int j = 0; j < in.dims[1]; ++j)
        for (int i = 0; i < in.dims[0]; ++i) {
          bool deep = in.at(i, j, k);
          for (int c = -reach; c <= reach && deep; ++c)
            for (int b = -reach; b <= reach && deep; ++b)
              for (int a = -reach; a <= reach && deep; ++a)
                if (a * a + b * b + c * c <= r2) deep = in.at(i + a, j + b, k + c);
          core.set(i, j, k, deep);
          any |= deep;
        }
    if (!any) return in;
    for (int k = 0; k < in.dims[2]; ++k)
      for (int j = 0; j < in.dims[1]; ++j)
        for (int i = 0; i < in.dims[0]; ++i) {
          bool reached = false;
          for (int c = -reach; c <= reach && !reached; ++c)
            for (int b = -reach; b <= reach && !reached; ++b)
              for (int a = -reach; a <= reach && !reached; ++a)
                reached = a * a + b * b + c * c <= r2 && core.at(i + a, j + b, k + c);
          out.set(i, j, k, in.at(i, j, k) && reached);
        }
    return out;
  };
  for (double radius : {1.0, 1.25, 2.5, 3.2}) {
    VoxelVolume opened = v, half;
    const size_t removed = openByBall(opened, radius, &half);
    const VoxelVolume want = reference(v, radius), want_half = reference(v, 0.5 * radius);
    EXPECT_EQ(removed, v.insideCount() - want.insideCount()) << "radius " << radius;
    EXPECT_TRUE(opened.inside == want.inside) << "radius " << radius;
    EXPECT_TRUE(half.inside == want_half.inside) << "half of radius " << radius;
  }
}

// The working-voxel resampling against its definition (a coarse voxel is inside when at least
// half of its block is), on boxes whose sizes are not multiples of the factor.
TEST(SkeletonMorphology, DownsampledKeepsBlocksAtLeastHalfInside) {
  VoxelVolume v(23, 17, 31, 0.005);
  v.origin_ijk = {4, -7, 2};
  uint32_t seed = 12345;
  for (auto& x : v.inside) x = ((seed = seed * 1664525u + 1013904223u) >> 28) < 7;
  for (int f : {2, 3}) {
    const VoxelVolume d = downsampled(v, f);
    ASSERT_EQ(d.dims[0], (23 + f - 1) / f);
    ASSERT_EQ(d.dims[1], (17 + f - 1) / f);
    ASSERT_EQ(d.dims[2], (31 + f - 1) / f);
    EXPECT_DOUBLE_EQ(d.voxel_size, 0.005 * f);
    for (int k = 0; k < d.dims[2]; ++k)
      for (int j = 0; j < d.dims[1]; ++j)
        for (int i = 0; i < d.dims[0]; ++i) {
          int n = 0;
          for (int c = 0; c < f; ++c)
            for (int b = 0; b < f; ++b)
              for (int a = 0; a < f; ++a) n += v.at(i * f + a, j * f + b, k * f + c);
          ASSERT_EQ(d.at(i, j, k), n >= (f * f * f + 1) / 2 ? 1 : 0)
              << "factor " << f << " at " << i << "," << j << "," << k;
        }
  }
}

// The opening removes what a ball of its radius cannot reach (a thin rod, a ridge) and leaves
// the body, also where the body touches the box's edge.
TEST(SkeletonMorphology, OpeningRemovesThinRodsKeepsTheBody) {
  VoxelVolume v(60, 40, 40, 0.005);
  drawCapsule(v, {0, 20, 20}, {30, 20, 20}, 10);  // touches the box's x = 0 face
  drawCapsule(v, {30, 20, 20}, {58, 20, 20}, 1.5);
  const size_t before = v.insideCount();
  VoxelVolume opened = v;
  const size_t removed = openByBall(opened, 3.0);
  EXPECT_EQ(opened.insideCount() + removed, before);
  EXPECT_EQ(opened.at(55, 20, 20), 0) << "the rod survived";
  EXPECT_EQ(opened.at(0, 20, 20), 1) << "the body was cut at the box's edge";
  EXPECT_EQ(opened.at(15, 20, 20), 1);
  // Only the rod and the body's discretisation roughness go.
  EXPECT_LT(removed, size_t(3.14159 * 2.5 * 2.5 * 32 + 0.05 * before));
  // Nothing as thick as the ball: left as it is.
  VoxelVolume thin_only(30, 30, 30, 0.005);
  drawCapsule(thin_only, {5, 15, 15}, {25, 15, 15}, 2);
  const size_t n = thin_only.insideCount();
  EXPECT_EQ(openByBall(thin_only, 3.0), 0u);
  EXPECT_EQ(thin_only.insideCount(), n);
}

// A head on a neck thinner than the opening's ball: the full opening would cut it off as a
// second large piece, so a smaller one is used and the skeleton stays one piece.
TEST(SkeletonGraph, OpeningNeverSplitsTheBody) {
  VoxelVolume v(30, 30, 70, 0.01);
  drawBall(v, {15, 15, 15}, 11);
  drawBall(v, {15, 15, 52}, 11);
  drawCapsule(v, {15, 15, 20}, {15, 15, 48}, 2);
  SkeletonStats stats;
  const Skeleton s = skeletonFromVolume(v, {}, &stats, "synthetic");
  expectConsistent(s);
  EXPECT_EQ(skeletonComponents(s), 1);
  EXPECT_GT(stats.open_radius, 0.0);
  EXPECT_LT(stats.open_radius, SkeletonOptions{}.open_radius);
}

// An arm the hull makes thinner than the opening's ball along all its length (4.4 cm across
// against the ball's 5 cm, 1 % of the body): the opening erases it whole, and it is put back
// where an opening at half the radius keeps it. A stub as thin but short (a bump, 0.2 %) is
// not.
TEST(SkeletonGraph, OpeningPutsBackALimbItErasedWhole) {
  VoxelVolume v(80, 40, 110, 0.01);
  drawCapsule(v, {20, 20, 15}, {20, 20, 95}, 14);  // trunk
  drawCapsule(v, {30, 20, 60}, {75, 20, 60}, 2.2);  // arm
  drawCapsule(v, {30, 20, 30}, {37, 20, 30}, 2.2);  // bump
  auto endAt = [](const Skeleton& s, float x) {
    bool found = false;
    for (const auto& n : s.nodes)
      found |= n.kind == SkeletonNode::Kind::kEndpoint && n.position.x() > x;
    return found;
  };
  // The arm is short beside so thick a trunk: the short-limb rule would prune it.
  SkeletonOptions options;
  options.graph.short_limb_ratio = 0;
  SkeletonStats stats;
  const Skeleton s = skeletonFromVolume(v, options, &stats, "synthetic");
  expectConsistent(s);
  EXPECT_EQ(skeletonComponents(s), 1);
  EXPECT_EQ(stats.open_radius, SkeletonOptions{}.open_radius);
  EXPECT_TRUE(endAt(s, 0.65f)) << "the arm has no branch to its end";
  EXPECT_GT(stats.restored_voxels, 300u);
  EXPECT_LT(stats.restored_voxels, 900u) << "more than the arm came back";
  options.restore_limb_fraction = 0;
  const Skeleton erased = skeletonFromVolume(v, options, &stats, "synthetic");
  EXPECT_FALSE(endAt(erased, 0.4f)) << "the figure's arm survived the opening";
  EXPECT_EQ(stats.restored_voxels, 0u);
}

TEST(SkeletonGraph, EmptyVolumeGivesInvalidSkeleton) {
  const Skeleton s = skeletonOf(VoxelVolume(8, 8, 8, 0.005));
  EXPECT_FALSE(s.valid);
  EXPECT_TRUE(s.parts.empty());
}

TEST(SkeletonVdb, StreamRoundTripAndWorldPositions) {
  VoxelVolume v = tubeTree();
  v.origin_ijk = {-60, -20, 3};
  const auto bytes = vdbStreamFromVolume(v);
  const VoxelVolume back = volumeFromVdbStream(bytes, "frame 0");
  EXPECT_EQ(back.insideCount(), v.insideCount());
  EXPECT_DOUBLE_EQ(back.voxel_size, v.voxel_size);
  // Same world positions of the inside voxels (the box may be tighter).
  for (size_t c = 0; c < back.size(); ++c)
    if (back.inside[c]) {
      const Eigen::Vector3f w = back.worldPosition(c);
      const Eigen::Vector3d ijk = (w.cast<double>() / v.voxel_size).array().round();
      const int i = int(ijk.x()) - v.origin_ijk[0], j = int(ijk.y()) - v.origin_ijk[1],
                k = int(ijk.z()) - v.origin_ijk[2];
      ASSERT_EQ(v.at(i, j, k), 1);
    }
  const Skeleton a = skeletonFromVdbStream(bytes, SkeletonOptions::faithful(), nullptr, "frame 0");
  EXPECT_EQ(endpoints(a), 5);
  // The world position of the root tip: near voxel (60,20,5) + origin, times 5 mm.
  float lowest = 1e9f;
  for (const auto& n : a.nodes) lowest = std::min(lowest, n.position.z());
  EXPECT_GE(lowest, (3 + 5) * 0.005f - 1e-4f);
  EXPECT_LT(lowest, (3 + 5 + 8) * 0.005f);
}

TEST(SkeletonVdb, BadStreamsAreClearErrors) {
  try {
    volumeFromVdbStream({1, 2, 3, 4, 5}, "clip a frame 9");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.where(), "clip a frame 9");
    EXPECT_NE(e.why().find("OpenVDB"), std::string::npos) << e.why();
  }
  EXPECT_THROW(volumeFromVdbStream({}, "frame 1"), Error);
  // An empty grid has no inside.
  VoxelVolume empty(4, 4, 4, 0.005);
  try {
    volumeFromVdbStream(vdbStreamFromVolume(empty), "frame 2");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(e.why().find("no inside"), std::string::npos) << e.why();
  }
}

TEST(SkeletonVdb, MeshVoxelizationIsSolid) {
  // A closed cube mesh, 10 cm: about (0.1/0.005)^3 = 8000 voxels inside.
  Mesh m;
  for (int i = 0; i < 8; ++i)
    m.positions.emplace_back((i & 1) * 0.1f, ((i >> 1) & 1) * 0.1f, ((i >> 2) & 1) * 0.1f);
  const uint32_t f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                             {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (const auto& t : f) m.triangles.push_back({t[0], t[1], t[2]});
  const VoxelVolume v = voxelizeMesh(m, 0.005, "cube");
  EXPECT_NEAR(double(v.insideCount()), 8000.0, 1300.0);
  EXPECT_EQ(countComponents26(v), 1);
}

TEST(SkeletonStatsJson, HasTheCounts) {
  SkeletonStats st;
  st.parts = 7;
  st.endpoints = 5;
  const nlohmann::json j = toJson(st);
  EXPECT_EQ(j.at("parts"), 7);
  EXPECT_EQ(j.at("endpoints"), 5);
}

}  // namespace
}  // namespace mugen::skeleton
