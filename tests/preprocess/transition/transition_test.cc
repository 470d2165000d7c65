#include "preprocess/transition/interpolate.h"
#include "preprocess/transition/refine.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

#include "core/clip.h"
#include "core/error.h"
#include "core/graph.h"
#include "preprocess/link/match.h"
#include "preprocess/link/search.h"
#include "preprocess/transition/point_grid.h"
#include "preprocess/transition/transition_builder.h"
#include "tests/support/mesh_metrics.h"
#include "tests/support/test_support.h"

namespace mugen::transition {
namespace {

using Vec3 = Eigen::Vector3f;

// An arm of two 30 cm segments from the shoulder at the origin, the elbow bent by `bend`
// radians (about +Z) and the whole arm turned by `yaw`; `n` points per segment.
std::vector<Vec3> arm(double bend, double yaw, int n = 8) {
  std::vector<Vec3> pts;
  const Eigen::AngleAxisf turn(static_cast<float>(yaw), Vec3::UnitZ());
  for (int i = 0; i <= n; ++i) pts.push_back(turn * Vec3(0.3f * i / n, 0, 1.4f));
  const Vec3 elbow = pts.back();
  const Vec3 dir = turn * (Eigen::AngleAxisf(static_cast<float>(bend), Vec3::UnitZ()) * Vec3(1, 0, 0));
  for (int i = 1; i <= n; ++i) pts.push_back(elbow + dir * (0.3f * i / n));
  return pts;
}

PartPairs onePart(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  PartPairs p;
  p.source = {a};
  p.target = {b};
  p.source_start_node = {0};
  p.source_end_node = {1};
  return p;
}

std::vector<float> segmentLengths(const std::vector<Vec3>& pts) {
  std::vector<float> l;
  for (size_t i = 1; i < pts.size(); ++i) l.push_back((pts[i] - pts[i - 1]).norm());
  return l;
}

TEST(SkeletonInterpolation, WithItselfGivesItself) {
  const auto a = arm(0.7, 0.2);
  const PartPairs p = onePart(a, a);
  for (double t : {0.0, 0.1, 0.5, 0.93, 1.0}) {
    const auto s = interpolateSkeleton(p, t);
    ASSERT_EQ(s[0].size(), a.size());
    for (size_t i = 0; i < a.size(); ++i) EXPECT_LT((s[0][i] - a[i]).norm(), 1e-6f) << "t " << t;
  }
}

TEST(SkeletonInterpolation, KeepsSegmentLengthsWhereLinearBlendingShrinksThem) {
  // Straight arm to an elbow bent by 120 degrees, with the upper arm turned too.
  const auto a = arm(0.0, 0.0), b = arm(2.1, 0.6);
  const PartPairs p = onePart(a, b);
  const auto la = segmentLengths(a), lb = segmentLengths(b);
  double worst_ours = 0, worst_linear_ratio = 1;
  for (int k = 1; k < 10; ++k) {
    const double t = k / 10.0;
    const auto ours = segmentLengths(interpolateSkeleton(p, t)[0]);
    const auto lin = segmentLengths(interpolateSkeletonLinear(p, t)[0]);
    for (size_t i = 0; i < la.size(); ++i) {
      const double expect = (1 - t) * la[i] + t * lb[i];
      worst_ours = std::max(worst_ours, std::abs(ours[i] - expect) / expect);
      worst_linear_ratio = std::min(worst_linear_ratio, lin[i] / expect);
    }
  }
  EXPECT_LT(worst_ours, 0.01) << "segment vectors keep lengths within 1 %";
  EXPECT_LT(worst_linear_ratio, 0.9) << "plain linear blending shortens the bending arm";
  // The ends: exactly the source and the target.
  const auto s0 = interpolateSkeleton(p, 0)[0], s1 = interpolateSkeleton(p, 1)[0];
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_LT((s0[i] - a[i]).norm(), 1e-5f);
    EXPECT_LT((s1[i] - b[i]).norm(), 1e-5f);
  }
}

TEST(SkeletonInterpolation, PartsStayJoinedAtJunctions) {
  // A trunk and two branches from its top; the branches start where the trunk ends.
  PartPairs p;
  std::vector<Vec3> trunk_a, trunk_b, l_a, l_b, r_a, r_b;
  for (int i = 0; i <= 6; ++i) {
    trunk_a.push_back({0, 0, 0.1f * i});
    trunk_b.push_back({0.02f * i * i / 6.0f, 0, 0.1f * i});  // leaning
  }
  for (int i = 0; i <= 5; ++i) {
    l_a.push_back(trunk_a.back() + Vec3(-0.06f * i, 0, 0));
    l_b.push_back(trunk_b.back() + Vec3(-0.04f * i, 0, 0.045f * i));
    r_a.push_back(trunk_a.back() + Vec3(0.06f * i, 0, 0));
    r_b.push_back(trunk_b.back() + Vec3(0.05f * i, 0, -0.03f * i));
  }
  p.source = {trunk_a, l_a, r_a};
  p.target = {trunk_b, l_b, r_b};
  p.source_start_node = {0, 1, 1};
  p.source_end_node = {1, 2, 3};
  for (double t : {0.25, 0.5, 0.75}) {
    const auto s = interpolateSkeleton(p, t);
    EXPECT_LT((s[1].front() - s[0].back()).norm(), 1e-6f);
    EXPECT_LT((s[2].front() - s[0].back()).norm(), 1e-6f);
    const Skeleton sk = skeletonFromParts(s, p);
    EXPECT_EQ(sk.nodes.size(), 4u);
    EXPECT_EQ(sk.junctionCount(), 1);
    EXPECT_EQ(sk.endpointCount(), 3);
  }
}

double meanPointDistance(const Skeleton& s, const std::vector<std::vector<Vec3>>& parts) {
  double sum = 0;
  size_t n = 0;
  for (size_t k = 0; k < parts.size(); ++k)
    for (size_t p = 0; p < parts[k].size(); ++p, ++n) sum += (s.parts[k].points[p] - parts[k][p]).norm();
  return sum / static_cast<double>(n);
}

TEST(SkeletonInterpolation, TransitionSkeletonsReachTheTargetWhereTopologiesDisagree) {
  // In the source the branch starts where the trunk ends; in the target it starts 20 cm beside
  // it (carved hulls thin into different trees). Kept joined all the way, the branch would start
  // at the trunk's end to the last frame and miss the target by the whole gap.
  PartPairs p;
  std::vector<Vec3> trunk, branch_a, branch_b;
  for (int i = 0; i <= 6; ++i) trunk.push_back({0, 0, 0.1f * i});
  for (int i = 0; i <= 5; ++i) {
    branch_a.push_back(trunk.back() + Vec3(0.06f * i, 0, 0));
    branch_b.push_back(trunk.back() + Vec3(0.2f + 0.06f * i, 0, 0.01f * i));
  }
  p.source = {trunk, branch_a};
  p.target = {trunk, branch_b};
  p.source_start_node = {0, 1};
  p.source_end_node = {1, 2};
  TransitionOptions opt;
  const TransitionFrames tf = interpolateTransition(Mesh{}, Mesh{}, p, opt);
  ASSERT_EQ(tf.skeletons.size(), 10u);
  // Kept joined, the part placed second is bent over its whole length to close the 20 cm gap.
  const double joined_miss = meanPointDistance(skeletonFromParts(interpolateSkeleton(p, tf.blend.back()), p), p.target);
  EXPECT_GT(joined_miss, 0.04) << "the joined interpolation alone misses the target";
  // Handed over to the free parts, only the shared node is left between the two ends (two
  // points of 13, 10 cm off each); the rest lies on the target.
  EXPECT_LT(meanPointDistance(tf.skeletons.back(), p.target), 0.02);
  // The first frame is one small step from the source (blend 0.023 of the branch's 20 cm).
  EXPECT_LT(meanPointDistance(tf.skeletons.front(), p.source), 0.006);
  for (const Skeleton& s : tf.skeletons) {
    EXPECT_EQ(s.junctionCount(), 1);
    EXPECT_EQ(s.parts[1].points.front(), s.parts[0].points.back()) << "still joined";
  }
}

// A closed tube (capsule-ish) of radius r around the polyline, with caps.
Mesh tube(const std::vector<Vec3>& axis, float r, int ring = 16) {
  Mesh m;
  const size_t n = axis.size();
  for (size_t i = 0; i < n; ++i) {
    const Vec3 d = (i + 1 < n ? axis[i + 1] - axis[i] : axis[i] - axis[i - 1]).normalized();
    const Vec3 u = d.unitOrthogonal(), v = d.cross(u);
    for (int k = 0; k < ring; ++k) {
      const float a = 2 * static_cast<float>(M_PI) * k / ring;
      m.positions.push_back(axis[i] + r * (std::cos(a) * u + std::sin(a) * v));
      m.colors.push_back({static_cast<uint8_t>(100 + 10 * (i % 10)), 80, 60});
    }
  }
  auto id = [&](size_t i, int k) { return static_cast<uint32_t>(i * ring + (k % ring)); };
  for (size_t i = 0; i + 1 < n; ++i)
    for (int k = 0; k < ring; ++k) {
      m.triangles.push_back({id(i, k), id(i + 1, k), id(i, k + 1)});
      m.triangles.push_back({id(i, k + 1), id(i + 1, k), id(i + 1, k + 1)});
    }
  const uint32_t c0 = static_cast<uint32_t>(m.positions.size());
  m.positions.push_back(axis.front() - r * (axis[1] - axis[0]).normalized());
  m.colors.push_back({90, 80, 60});
  const uint32_t c1 = static_cast<uint32_t>(m.positions.size());
  m.positions.push_back(axis.back() + r * (axis[n - 1] - axis[n - 2]).normalized());
  m.colors.push_back({90, 80, 60});
  for (int k = 0; k < ring; ++k) {
    m.triangles.push_back({c0, id(0, k), id(0, k + 1)});
    m.triangles.push_back({c1, id(n - 1, k + 1), id(n - 1, k)});
  }
  // Orient outward: flip everything if the volume came out negative.
  if (m.signedVolume() < 0)
    for (auto& t : m.triangles) std::swap(t[1], t[2]);
  m.computeNormals();
  return m;
}

double meanDistanceToVertices(const Mesh& a, const Mesh& b) {
  double s = 0;
  for (const auto& p : a.positions) {
    float best = 1e9f;
    for (const auto& q : b.positions) best = std::min(best, (p - q).squaredNorm());
    s += std::sqrt(best);
  }
  return s / a.positions.size();
}

TEST(MeshInterpolation, BendingTubeStaysClosedWholeAndKeepsItsVolume) {
  const auto a = arm(0.0, 0.0, 10), b = arm(1.2, 0.3, 10);
  const Mesh ma = tube(a, 0.05f), mb = tube(b, 0.05f);
  ASSERT_TRUE(ma.isClosed());
  const PartPairs p = onePart(a, b);
  TransitionOptions opt;
  opt.frames = 10;
  const TransitionFrames tf = interpolateTransition(ma, mb, p, opt);
  ASSERT_EQ(tf.meshes.size(), 10u);
  const double v_mean = 0.5 * (ma.signedVolume() + mb.signedVolume());
  for (size_t k = 0; k < tf.meshes.size(); ++k) {
    const Mesh& m = tf.meshes[k];
    EXPECT_TRUE(m.isClosed()) << "frame " << k;
    EXPECT_EQ(m.connectedComponents(), 1) << "frame " << k;
    EXPECT_NEAR(m.signedVolume() / v_mean, 1.0, 0.10) << "frame " << k;
    EXPECT_EQ(tf.skeletons[k].partCount(), 1u);
  }
  // The ends of the transition lie next to the frames they join.
  EXPECT_LT(meanDistanceToVertices(tf.meshes.front(), ma), 0.02);
  EXPECT_LT(meanDistanceToVertices(tf.meshes.back(), mb), 0.02);
  // No tearing: edges change smoothly from frame to frame.
  double prev = mugen::test::meanEdge(ma);
  for (const Mesh& m : tf.meshes) {
    const double cur = mugen::test::meanEdge(m);
    EXPECT_NEAR(cur / prev, 1.0, 0.05);
    prev = cur;
  }
}

TEST(MeshInterpolation, ATurningTubeKeepsItsGirthHalfWay) {
  // A tube bent by 1.2 rad along its length: blending the followed points' motions over the mesh
  // turns its cross-sections with them; smoothing each vertex's departure from the straight blend
  // (the alternative) flattens them half way, where the straight blend cuts the corner.
  const auto a = arm(0.0, 0.0, 10), b = arm(1.2, 0.3, 10);
  const Mesh ma = tube(a, 0.05f), mb = tube(b, 0.05f);
  const PartPairs p = onePart(a, b);
  auto worstVolume = [&](bool blend_transforms) {
    TransitionOptions opt;
    opt.frames = 10;
    opt.morph.blend_transforms = blend_transforms;
    const TransitionFrames tf = interpolateTransition(ma, mb, p, opt);
    const double v_mean = 0.5 * (ma.signedVolume() + mb.signedVolume());
    double worst = 0;
    for (const Mesh& m : tf.meshes) worst = std::max(worst, std::abs(m.signedVolume() / v_mean - 1));
    return worst;
  };
  const double blended = worstVolume(true), departure = worstVolume(false);
  std::printf("worst volume change: point motions blended %.2f %%, departures smoothed %.2f %%\n", 100 * blended,
              100 * departure);
  EXPECT_LT(blended, 0.8 * departure);  // measured: 6.0 % against 8.6 %
}

TEST(MeshInterpolation, AMeshWithItselfStaysItself) {
  // Identical ends (a periodic motion joined a period apart): every in-between frame is the frame.
  const auto a = arm(0.6, 0.1, 10);
  const Mesh ma = tube(a, 0.05f);
  TransitionOptions opt;
  opt.frames = 6;
  const TransitionFrames tf = interpolateTransition(ma, ma, onePart(a, a), opt);
  ASSERT_EQ(tf.meshes.size(), 6u);
  for (const Mesh& m : tf.meshes) {
    ASSERT_EQ(m.positions.size(), ma.positions.size());
    double worst = 0;
    for (size_t i = 0; i < m.positions.size(); ++i) worst = std::max(worst, double((m.positions[i] - ma.positions[i]).norm()));
    EXPECT_LT(worst, 1e-5);
    EXPECT_EQ(m.colors, ma.colors);
  }
}

TEST(MeshInterpolation, EachHalfStartsFromTheVerticesOfTheFrameItJoins) {
  // The first frames carry the source's vertices, the others the target's: the first and last
  // frames lie a small step from the ends, whatever the meshes' vertex counts. The source has
  // fewer triangles and so longer edges; edge splits bring the frames' mean edges onto an even
  // schedule from the source's to the target's, so that the change of connectivity does not
  // show as a jump.
  const auto a = arm(0.0, 0.0, 10), b = arm(0.5, 0.2, 12);
  const Mesh ma = tube(a, 0.05f, 16), mb = tube(b, 0.05f, 18);
  ASSERT_LT(ma.triangles.size(), mb.triangles.size());
  TransitionOptions opt;
  opt.frames = 9;
  PartPairs p = onePart(a, link::resamplePolyline(b, static_cast<int>(a.size())));
  const TransitionFrames tf = interpolateTransition(ma, mb, p, opt);
  ASSERT_EQ(tf.meshes.size(), 9u);
  const int s = tf.switch_after;  // frames 0 .. s - 1 are the source's
  ASSERT_GE(s, 1);
  ASSERT_LE(s, 8);
  size_t refined = 0;
  for (int k = 0; k < 9; ++k) {
    const Mesh& m = tf.meshes[k];
    const Mesh& own = k < s ? ma : mb;
    ASSERT_GE(m.triangles.size(), own.triangles.size()) << "frame " << k;
    refined += m.triangles.size() > own.triangles.size() ? 1 : 0;
    EXPECT_EQ(m.positions.size() - own.positions.size(), (m.triangles.size() - own.triangles.size()) / 2) << "frame " << k;
    // The frame's own vertices come first, in order (the splits' midpoints are appended).
    for (size_t i = 0; i < own.triangles.size(); ++i)
      if (m.triangles[i] != own.triangles[i]) {
        // A split triangle keeps its first corner or its second and gains a new vertex.
        const auto& t = m.triangles[i];
        EXPECT_TRUE(*std::max_element(t.begin(), t.end()) >= own.positions.size()) << "frame " << k << " triangle " << i;
      }
    EXPECT_TRUE(m.isClosed()) << "frame " << k;
  }
  EXPECT_GT(refined, 0u);
  // The mean edge from the source frame through the transition to the target frame: refined, no
  // step is much more than an even share of the whole change; unrefined, the switch jumps (the
  // counts' ratio alone is 8 % in edge length here).
  auto worstStep = [&](const TransitionFrames& frames) {
    double worst = 0, prev = mugen::test::meanEdge(ma);
    for (const Mesh& m : frames.meshes) {
      worst = std::max(worst, std::abs(mugen::test::meanEdge(m) - prev));
      prev = mugen::test::meanEdge(m);
    }
    return std::max(worst, std::abs(mugen::test::meanEdge(mb) - prev));
  };
  const double even = std::abs(mugen::test::meanEdge(mb) - mugen::test::meanEdge(ma)) / 10;
  TransitionOptions plain = opt;
  plain.refine = false;
  const TransitionFrames unrefined = interpolateTransition(ma, mb, p, plain);
  std::printf("mean edge step: even %.3f mm, refined worst %.3f mm, unrefined worst %.3f mm\n", even * 1000,
              worstStep(tf) * 1000, worstStep(unrefined) * 1000);
  EXPECT_LT(worstStep(tf), 1.5 * even);
  EXPECT_GT(worstStep(unrefined), 3 * even);
  for (int k = 0; k < 9; ++k)
    EXPECT_EQ(unrefined.meshes[k].triangles.size(), (k < unrefined.switch_after ? ma : mb).triangles.size());
  // The arm's tip moves about 19 cm; a tenth of it is the step.
  EXPECT_LT(meanDistanceToVertices(tf.meshes.front(), ma), 0.012);
  EXPECT_LT(meanDistanceToVertices(tf.meshes.back(), mb), 0.012);
  // Across the change of connectivity the shape goes on smoothly.
  EXPECT_LT(meanDistanceToVertices(tf.meshes[s - 1], tf.meshes[s]), 0.015);
}

TEST(MeshInterpolation, EasedTimingLeavesAndReachesTheEndsGently) {
  EXPECT_DOUBLE_EQ(easedBlend(0.3, 0.0), 0.3);
  EXPECT_DOUBLE_EQ(easedBlend(0.0, 1.0), 0.0);
  EXPECT_DOUBLE_EQ(easedBlend(0.5, 1.0), 0.5);
  EXPECT_DOUBLE_EQ(easedBlend(1.0, 1.0), 1.0);
  EXPECT_LT(easedBlend(1.0 / 11, 1.0), 0.3 / 11);  // smoothstep: a quarter of the even step
  const auto a = arm(0.0, 0.0, 10), b = arm(0.8, 0.2, 10);
  const Mesh ma = tube(a, 0.05f), mb = tube(b, 0.05f);
  TransitionOptions even, eased;
  even.ease = 0;
  const TransitionFrames te = interpolateTransition(ma, mb, onePart(a, b), even);
  const TransitionFrames ts = interpolateTransition(ma, mb, onePart(a, b), eased);
  ASSERT_EQ(ts.blend.size(), 10u);
  EXPECT_DOUBLE_EQ(te.blend[0], te.t[0]);
  EXPECT_LT(ts.blend[0], te.blend[0]);
  EXPECT_LT(meanDistanceToVertices(ts.meshes.front(), ma), 0.5 * meanDistanceToVertices(te.meshes.front(), ma));
  EXPECT_LT(meanDistanceToVertices(ts.meshes.back(), mb), 0.5 * meanDistanceToVertices(te.meshes.back(), mb));
}

TEST(SkeletonInterpolation, TargetPartsRunningTheOtherWayAreTurnedRound) {
  const auto a = arm(0.3, 0.1, 10), b = arm(0.5, 0.2, 10), c = arm(0.0, 0.0, 10);
  PartPairs p;
  p.source = {a, c};
  p.target = {std::vector<Vec3>(b.rbegin(), b.rend()), c};  // the first paired end to end
  EXPECT_EQ(orientTargetParts(&p), 1u);
  EXPECT_EQ(p.target[0], b);
  EXPECT_EQ(p.target[1], c);
  EXPECT_EQ(orientTargetParts(&p), 0u);  // already oriented
  p.target.pop_back();
  EXPECT_THROW(orientTargetParts(&p), Error);
}

TEST(EdgeSplits, KeepTheShapeClosedAndWholeAndAnyPrefixApplies) {
  const auto a = arm(0.7, 0.2, 10);
  Mesh m = tube(a, 0.05f, 12);
  m.colors.assign(m.positions.size(), Rgb{10, 200, 30});
  const std::vector<EdgeSplit> plan = planSplits(m, 40);
  ASSERT_EQ(plan.size(), 40u);
  // Longest first, and no two splits touch one triangle.
  std::vector<int> uses(m.triangles.size(), 0);
  float prev = std::numeric_limits<float>::max();
  for (const EdgeSplit& e : plan) {
    ++uses[e.first];
    ++uses[e.second];
    const Triangle& t = m.triangles[e.first];
    const float len = (m.positions[t[e.first_corner]] - m.positions[t[(e.first_corner + 1) % 3]]).norm();
    EXPECT_LE(len, prev);
    prev = len;
  }
  EXPECT_EQ(*std::max_element(uses.begin(), uses.end()), 1);
  for (size_t n : {size_t{0}, size_t{1}, size_t{17}, size_t{40}}) {
    const Mesh r = applySplits(m, plan, n);
    EXPECT_EQ(r.triangles.size(), m.triangles.size() + 2 * n);
    EXPECT_EQ(r.positions.size(), m.positions.size() + n);
    EXPECT_TRUE(r.isClosed()) << n;
    EXPECT_EQ(r.connectedComponents(), 1) << n;
    // Midpoints on the edges: the surface is the same one.
    EXPECT_NEAR(r.area(), m.area(), 1e-6 * m.area()) << n;
    EXPECT_NEAR(r.signedVolume(), m.signedVolume(), 1e-5 * m.signedVolume()) << n;
    EXPECT_EQ(r.colors.size(), r.positions.size());
    if (n > 0) {
      EXPECT_EQ(r.colors.back(), (Rgb{10, 200, 30}));
      EXPECT_LT(mugen::test::meanEdge(r), mugen::test::meanEdge(m)) << n;
    }
  }
  // Asking for more splits than there are independent edges gives what there is.
  EXPECT_LE(planSplits(m, 100000).size(), m.triangles.size() / 2);
}

TEST(EdgeSplits, CountForAMeanEdgeAgreesWithApplyingThem) {
  const auto a = arm(0.7, 0.2, 10);
  const Mesh m = tube(a, 0.05f, 12);
  const std::vector<EdgeSplit> plan = planSplits(m, m.triangles.size() / 8);
  const double full = mugen::test::meanEdge(m);
  EXPECT_DOUBLE_EQ(transition::meanEdgeLength(m.triangles, m.positions), full);
  // The positions may have moved since the plan (a carried mesh): stretch the tube along x.
  std::vector<Vec3> moved = m.positions;
  for (auto& q : moved) q.x() *= 1.1f;
  Mesh mm = m;
  mm.positions = moved;
  for (double drop : {0.0, 0.01, 0.03}) {
    const double target = mugen::test::meanEdge(mm) * (1 - drop);
    const size_t n = splitsToMeanEdge(m.triangles, moved, plan, target);
    // The nearest over every count, found by applying them.
    size_t best = 0;
    double best_gap = 1e9;
    for (size_t k = 0; k <= plan.size(); ++k) {
      const double gap = std::abs(mugen::test::meanEdge(applySplits(mm, plan, k)) - target);
      if (gap < best_gap - 1e-12) {
        best_gap = gap;
        best = k;
      }
    }
    EXPECT_EQ(n, best) << drop;
    if (drop == 0.0) {
      EXPECT_EQ(n, 0u);
    }
    if (drop > 0) {
      EXPECT_NEAR(mugen::test::meanEdge(applySplits(mm, plan, n)) / target, 1.0, 0.002) << drop;
    }
  }
  // Below what every planned split reaches: all of them.
  EXPECT_EQ(splitsToMeanEdge(m.triangles, m.positions, plan, 0.5 * full), plan.size());
}

TEST(EdgeSplits, RefuseAPlanThatDoesNotFitTheMesh) {
  const Mesh m = tube(arm(0.0, 0.0, 6), 0.05f, 8);
  const std::vector<EdgeSplit> plan = planSplits(m, 3);
  EXPECT_THROW(applySplits(m, plan, 4), Error);
  // The plan of another mesh: its triangles do not share the planned edges.
  Mesh other = m;
  std::reverse(other.triangles.begin(), other.triangles.end());
  EXPECT_THROW(applySplits(other, plan, 3), Error);
}

TEST(PointGrid, FindsTheSameNearestPointAsABruteForceScan) {
  std::vector<Vec3> pts;
  uint32_t state = 12345;
  auto rnd = [&] {
    state = state * 1664525u + 1013904223u;
    return static_cast<float>(state >> 8) / static_cast<float>(1u << 24);
  };
  for (int i = 0; i < 2000; ++i) pts.push_back(Vec3(rnd(), rnd() * 0.5f, rnd() * 2));
  const PointGrid grid(pts, 0.05f);
  std::vector<uint32_t> odd;
  for (uint32_t i = 1; i < pts.size(); i += 2) odd.push_back(i);
  const PointGrid odd_grid(pts, odd, 0.03f);
  for (int q = 0; q < 300; ++q) {
    // Queries inside and well outside the points' box.
    const Vec3 p(rnd() * 3 - 1, rnd() * 3 - 1, rnd() * 4 - 1);
    int64_t best = -1, best_odd = -1;
    float bd = 1e30f, bdo = 1e30f;
    for (uint32_t i = 0; i < pts.size(); ++i) {
      const float d = (pts[i] - p).squaredNorm();
      if (d < bd) bd = d, best = i;
      if (i % 2 == 1 && d < bdo) bdo = d, best_odd = i;
    }
    float d2 = 0;
    EXPECT_EQ(grid.nearest(p, &d2), best);
    EXPECT_FLOAT_EQ(d2, bd);
    EXPECT_EQ(odd_grid.nearest(p), best_odd);
  }
  EXPECT_EQ(PointGrid(pts, {}, 0.1f).nearest(Vec3::Zero()), -1);
  EXPECT_THROW(PointGrid(pts, 0.0f), Error);
}

// A frame whose skeleton failed is never a transition endpoint: the search only joins frames
// whose skeletons both exist.
TEST(TransitionEndpoints, FailedSkeletonsAreNeverJoined) {
  link::ClipSkeletons clip;
  clip.name = "wave";
  for (int f = 0; f < 40; ++f) {
    Skeleton s;
    const double phase = 2 * M_PI * f / 20.0;  // two periods: frames 20 apart match
    const auto pts = arm(0.6 + 0.5 * std::sin(phase), 0.0);
    s.nodes = {{pts.front(), SkeletonNode::Kind::kEndpoint}, {pts.back(), SkeletonNode::Kind::kEndpoint}};
    SkeletonPart part;
    part.points = pts;
    part.start_node = 0;
    part.end_node = 1;
    s.parts.push_back(part);
    s.valid = !(f == 25 || f == 5);  // thinning failed on these
    if (!s.valid) s.parts.clear();
    clip.frames.push_back(s);
  }
  link::SearchParams params;
  params.window = 1;
  const link::SearchResult r = link::searchTransitions({clip}, params);
  ASSERT_FALSE(r.transitions.empty()) << "the periodic clip links with itself";
  for (const auto& t : r.transitions) {
    EXPECT_NE(t.from_frame, 5u);
    EXPECT_NE(t.from_frame, 25u);
    EXPECT_NE(t.to_frame, 5u);
    EXPECT_NE(t.to_frame, 25u);
  }
}

// And should one reach the builder anyway (a hand-edited graph), it is refused with the
// transition named, not interpolated from an empty skeleton.
TEST(TransitionEndpoints, BuilderRefusesAFailedSkeletonNamingTheTransition) {
  test::TempDir dir;
  const auto pts = arm(0.5, 0.0);
  {
    ClipWriter w(dir.str("a.clip"), "a", 30);
    for (int f = 0; f < 3; ++f) {
      ClipFrame cf;
      cf.mesh = tube(pts, 0.05f);
      cf.skeleton.nodes = {{pts.front(), SkeletonNode::Kind::kEndpoint}, {pts.back(), SkeletonNode::Kind::kEndpoint}};
      SkeletonPart part;
      part.points = pts;
      part.start_node = 0;
      part.end_node = 1;
      cf.skeleton.parts.push_back(part);
      cf.skeleton.valid = f != 2;
      if (!cf.skeleton.valid) cf.skeleton = Skeleton{{}, {}, false};
      w.append(cf);
    }
    w.finish();
  }
  MotionGraph g;
  g.clips.push_back({"a", "a.clip", 3, 30});
  TransitionClipBuilder builder(dir.str(), BuilderOptions{});
  Transition good;
  good.from_clip = good.to_clip = 0;
  good.from_frame = 0;
  good.to_frame = 1;
  builder.build(g, 0, good);
  EXPECT_EQ(good.length, 10u);
  Transition bad = good;
  bad.to_frame = 2;
  try {
    builder.build(g, 1, bad);
    FAIL() << "a failed skeleton was joined";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("transition 1"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("skeleton failed"), std::string::npos) << e.what();
  }
}

TEST(TransitionStrip, RendersOneTilePerFrame) {
  const Mesh m = tube(arm(0.5, 0.0), 0.05f);
  const auto png = renderStripPng({&m, &m, &m}, {"a", "b", "c"}, 100, 150);
  ASSERT_GT(png.size(), 100u);
  EXPECT_EQ(png[1], 'P');
}

}  // namespace
}  // namespace mugen::transition
