// Skeleton similarity (the reference method's Eq. 1-4 and 6): two skeletons are translated so
// that their centroids meet, the target is turned about the vertical (+Z) by the angle that
// minimises the sum, over the source's points, of the distance to the nearest target point, and
// that minimum sum is the similarity. Parts are resampled (Eq. 6) first so that the point density
// does not depend on the thinning's voxel size and both skeletons are sampled alike.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "core/graph.h"
#include "core/skeleton.h"

namespace mugen::link {

struct MatchParams {
  // Eq. 6's R: a part of n thinned points keeps ceil(n / R) + 1 points (both ends included).
  double sample_rate = 4;
  // Coarse search: this many yaw angles evenly over the full turn, then Brent's method (golden
  // section with parabolic steps) inside the coarse step around the best ones.
  int coarse_steps = 16;
  double yaw_tolerance = 2e-3;  // radians; the refinement stops this close to the minimum
};

// Eq. 6.
int resampledCount(size_t n, double sample_rate);

// `count` points evenly spaced along the polyline's arc length, both ends kept.
std::vector<Eigen::Vector3f> resamplePolyline(const std::vector<Eigen::Vector3f>& points,
                                              int count);

// A skeleton ready for matching: resampled, centred on its centroid, stored as separate
// coordinate arrays (the nearest-neighbour loops run over them) padded with far-away points to a
// multiple of kLanes.
struct MatchSkeleton {
  static constexpr int kLanes = 8;
  bool valid = false;  // false: thinning failed or the skeleton is empty; it matches nothing
  int part_count = 0;
  int size = 0;  // resampled points (without the padding)
  Eigen::Vector3f centroid = Eigen::Vector3f::Zero();
  // Centred coordinates sorted by height (z ascending), padded. Sorted so that the points a
  // nearest-point search can reach form one short run of kLanes-point blocks when an upper bound
  // of the distance is known (a turn about +Z keeps heights; see the refinement).
  std::vector<float> x, y, z;
  std::vector<float> radius;    // hypot(x, y) per point: the most a point moves per radian of yaw
  std::vector<float> block_lo;  // per block of kLanes points: the lowest and highest real z in it
  std::vector<float> block_hi;
  std::vector<float> ox, oy;    // x, y in part order (part k is [part_begin[k], part_begin[k+1]))
  std::vector<int> part_begin;
  // The coarse yaw pass's points: every fourth point in part order, in runs of four neighbours
  // in height (so that the run of target blocks within reach of a run is short), the runs
  // farthest from the vertical through the centroid first (they move most when turned), so that
  // a bad yaw exceeds the running best, and stops, after few points. cr: their radius.
  std::vector<float> cx, cy, cz, cr;
  // Per point (in x, y, z's order): the nearest coarse point and the distance to it, so that a
  // coarse sample's distances bound every point's (triangle inequality).
  std::vector<int> coarse_near;
  std::vector<float> coarse_gap;
};

MatchSkeleton prepareForMatch(const Skeleton& s, const MatchParams& params);

// Whether two skeletons can be compared at all: both valid, equal part counts.
inline bool matchable(const MatchSkeleton& a, const MatchSkeleton& b) {
  return a.valid && b.valid && a.part_count == b.part_count;
}

// Eq. 1 for one yaw: the sum over the source's points of the distance to the nearest target
// point after the target is turned by `yaw` about +Z (both centred). Stops early, returning a
// partial sum above `bail`, once the sum exceeds `bail`.
double costAtYaw(const MatchSkeleton& source, const MatchSkeleton& target, double yaw,
                 double bail = 1e30);

// The same sum, one source point at a time, with no bail: the plain definition the fast
// evaluations are tested against.
double costAtYawReference(const MatchSkeleton& source, const MatchSkeleton& target, double yaw);

struct SkeletonMatch {
  bool matched = false;  // false: not matchable (invalid, part counts differ)
  double cost = 0;       // Eq. 4: sum of distances over the source's points, metres
  int points = 0;        // source points summed
  double yaw = 0;        // R_best: p_source = R_z(yaw) (p_target - g_target) + g_source
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();  // g_source - R_z(yaw) g_target
  Eigen::Isometry3d sourceFromTarget() const { return mugen::sourceFromTarget(yaw, translation); }
  double meanCost() const { return points > 0 ? cost / points : 0; }
};

SkeletonMatch matchSkeletons(const MatchSkeleton& source, const MatchSkeleton& target,
                             const MatchParams& params);
SkeletonMatch matchSkeletons(const Skeleton& source, const Skeleton& target,
                             const MatchParams& params);

// A person is nearly symmetric under a half turn, so the similarity has two deep basins half a
// turn apart and the skeletons alone cannot always tell front from back. This searches both
// explicitly: `near` is the best alignment within a quarter turn of `yaw`, `opposite` the best
// within a quarter turn of yaw + pi (each from a coarse pass over its half of the circle, every
// `coarse_steps`-th of a turn, refined by Brent's method inside one coarse step).
struct HalfTurnBasins {
  SkeletonMatch near, opposite;
};
HalfTurnBasins matchHalfTurnBasins(const MatchSkeleton& source, const MatchSkeleton& target,
                                   double yaw, const MatchParams& params);

// The yaw that best turns the target onto the source when point i of one corresponds to point i
// of the other (2D Procrustes, closed form); only meaningful when both have the same parts with
// the same resampled counts, and only used to order the coarse pass (which does not change its
// result). NaN when the part structures differ.
double predictedYaw(const MatchSkeleton& source, const MatchSkeleton& target);

// The brute-force baseline: every `step` radians over the full turn, no refinement.
SkeletonMatch matchSkeletonsBruteForce(const MatchSkeleton& source, const MatchSkeleton& target,
                                       double step);

// A lower bound of the similarity that holds for every yaw, cheap enough to evaluate for every
// frame pair: turning about +Z keeps each point's height above the centroid and its distance from
// the vertical through it, so the distance between two points is at least their distance in that
// (radius, height) half-plane. The target's nearest-point distance over the half-plane is
// tabulated on a grid; a source point then costs one look-up.
class CylinderBound {
 public:
  static constexpr float kCell = 0.01f;  // metres
  static constexpr int kRadiusCells = 128;
  static constexpr int kHeightCells = 256;  // centred on the centroid's height
  // Distances are tabulated up to this, then capped. A cap is what most weakens the bound on
  // pairs that are far apart: 10 cm needed 50,396 exact matches on the 8-camera demo's clips,
  // 12.75 cm 46,742, 25 cm 43,441, 40 cm 42,656 (each point's square of cells costs more to
  // stamp as the cap grows).
  static constexpr float kCap = 0.25f;
  // Distances are stored in whole units of kUnit, rounded down (table) or up (the source
  // point's offset from its cell centre), so that the sums are exact integers, the table is
  // 64 KiB (it stays in the L2 cache while every source frame is bounded against it), and the
  // bound stays a bound.
  static constexpr float kUnit = 0.0001f;
  using Units = uint16_t;
  using Cell = uint16_t;
  static_assert(kRadiusCells * kHeightCells <= 65536);

  // Builds the table for a target skeleton (reuses this object's memory).
  void build(const MatchSkeleton& target);

  // Per source skeleton: each point's cell and its distance from the cell's centre.
  struct Source {
    std::vector<Cell> cell;
    std::vector<Units> offset;  // kUnit, rounded up
  };
  static Source locate(const MatchSkeleton& source);

  // Never above costAtYaw(source, target, yaw) for any yaw.
  double bound(const Source& source) const;

 private:
  std::vector<Units> table_;  // kUnit, rounded down
  std::vector<float> squared_;  // build's working memory: the smallest squared distance per cell
};

// Part correspondence for interpolation (transitions morph part to part): for skeletons with equal part counts, after the
// target is aligned by `m`, the assignment of target parts to source parts that minimises the
// summed mean distance between corresponding parts (both resampled to the same count, compared
// start to start). correspondence[k] is the target part matched to source part k; empty when the
// skeletons are not matchable.
std::vector<int> correspondParts(const Skeleton& source, const Skeleton& target,
                                 const SkeletonMatch& m);

// Both skeletons' corresponding parts resampled to the same point count (Eq. 6 with the source
// part's count), the target aligned into the source's frame. parts_source[k] and parts_target[k]
// correspond and have equal sizes.
struct ResampledPair {
  std::vector<std::vector<Eigen::Vector3f>> parts_source;
  std::vector<std::vector<Eigen::Vector3f>> parts_target;  // aligned by the match
  std::vector<int> correspondence;
};
ResampledPair resamplePair(const Skeleton& source, const Skeleton& target, const SkeletonMatch& m,
                           double sample_rate);

}  // namespace mugen::link
