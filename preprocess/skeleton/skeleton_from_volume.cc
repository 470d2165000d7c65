#include "preprocess/skeleton/skeleton_from_volume.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/report.h"
#include "preprocess/skeleton/morphology.h"
#include "preprocess/skeleton/volume_vdb.h"

namespace mugen::skeleton {

nlohmann::json toJson(const SkeletonStats& s) {
  nlohmann::json bodies = nlohmann::json::array();
  for (const Body& b : s.bodies)
    bodies.push_back({{"voxels", b.voxels}, {"centre", {b.centre.x(), b.centre.y(), b.centre.z()}}});
  return {{"volume_voxels", s.volume_voxels},
          {"bodies", bodies},
          {"dropped_voxels", s.dropped_voxels},
          {"opened_voxels", s.opened_voxels},
          {"restored_voxels", s.restored_voxels},
          {"open_radius", s.open_radius},
          {"skeleton_voxels", s.skeleton_voxels},
          {"parts", s.parts},
          {"endpoints", s.endpoints},
          {"junctions", s.junctions},
          {"loops", s.graph.loops},
          {"components", s.graph.components},
          {"pruned_spurs", s.graph.pruned_spurs},
          {"merged_junctions", s.graph.merged_junctions},
          {"dropped_loops", s.graph.dropped_loops},
          {"broken_loops", s.graph.broken_loops},
          {"continued_limbs", s.graph.continued_limbs},
          {"sharpened_corners", s.graph.sharpened_corners},
          {"pruned_extra_ends", s.graph.pruned_extra_ends},
          {"fused", s.graph.fused},
          {"thin_ms", s.thin_ms},
          {"graph_ms", s.graph_ms}};
}

size_t dropSmallComponents(VoxelVolume& v, double fraction) {
  if (fraction <= 0) return 0;
  std::vector<int> labels;
  const int n = countComponents26(v, &labels);
  if (n <= 1) return 0;
  std::vector<size_t> sizes(n, 0);
  for (int l : labels)
    if (l >= 0) ++sizes[l];
  const size_t largest = *std::max_element(sizes.begin(), sizes.end());
  size_t dropped = 0;
  for (size_t i = 0; i < v.size(); ++i)
    if (labels[i] >= 0 && double(sizes[labels[i]]) < fraction * double(largest)) {
      v.inside[i] = 0;
      ++dropped;
    }
  return dropped;
}

std::vector<Body> keepLargestBody(VoxelVolume& v) {
  std::vector<int> labels;
  const int n = countComponents26(v, &labels);
  std::vector<Body> bodies(n);
  for (size_t i = 0; i < v.size(); ++i) {
    if (labels[i] < 0) continue;
    const auto c = v.coords(i);
    Body& b = bodies[labels[i]];
    ++b.voxels;
    b.centre += Eigen::Vector3d(c[0], c[1], c[2]);
  }
  std::vector<int> order(n);
  for (int i = 0; i < n; ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return bodies[a].voxels > bodies[b].voxels; });
  std::vector<Body> sorted;
  for (int i : order) {
    Body b = bodies[i];
    const Eigen::Vector3d ijk = b.centre / double(std::max<size_t>(1, b.voxels));
    b.centre = v.world_origin +
               v.voxel_size * (Eigen::Vector3d(v.origin_ijk[0], v.origin_ijk[1], v.origin_ijk[2]) + ijk);
    sorted.push_back(b);
  }
  if (n > 1)
    for (size_t i = 0; i < v.size(); ++i)
      if (labels[i] >= 0 && labels[i] != order[0]) v.inside[i] = 0;
  return sorted;
}

namespace {

ThinResult prepareAndThin(const VoxelVolume& volume, const SkeletonOptions& options,
                          SkeletonStats& stats, const std::string& where) {
  Stopwatch thin_clock;
  const VoxelVolume* input = &volume;
  VoxelVolume kept;
  const int factor = options.working_voxel > 0
                         ? int(std::floor(options.working_voxel / volume.voxel_size + 1e-6))
                         : 1;
  if (factor > 1) {
    kept = downsampled(volume, factor);
    input = &kept;
  }
  if (options.min_component_fraction > 0 || options.open_radius > 0 || options.performer_only) {
    if (input != &kept) kept = volume;
    stats.dropped_voxels = dropSmallComponents(kept, options.min_component_fraction);
    if (options.performer_only) stats.bodies = keepLargestBody(kept);
    if (options.open_radius > 0) {
      // The opening can cut thin necks. What it cuts off small (a hand at a thin wrist) is
      // dropped like a ghost; if it splits the body into large pieces (a head at a thin neck),
      // the opening is retried at half and a quarter of the radius, then left out: it must not
      // disconnect.
      const int before = countComponents26(kept);
      for (double radius = options.open_radius; radius > options.open_radius / 5; radius /= 2) {
        VoxelVolume opened = kept;
        VoxelVolume half;
        const size_t removed = openByBall(opened, radius / opened.voxel_size,
                                          options.restore_limb_fraction > 0 ? &half : nullptr);
        const size_t dropped = dropSmallComponents(opened, options.min_component_fraction);
        if (countComponents26(opened) > before) continue;
        stats.opened_voxels = removed;
        stats.dropped_voxels += dropped;
        stats.open_radius = radius;
        if (options.restore_limb_fraction > 0)
          stats.restored_voxels = restoreErasedLimbs(
              half, opened,
              size_t(std::ceil(options.restore_limb_fraction * double(opened.insideCount()))));
        kept = std::move(opened);
        break;
      }
    }
    input = &kept;
  }
  ThinResult t = thin(*input, options.thin, where);
  stats.thin_ms = thin_clock.seconds() * 1e3;
  stats.skeleton_voxels = t.voxels.size();
  return t;
}

}  // namespace

ThinResult thinForSkeleton(const VoxelVolume& volume, const SkeletonOptions& options,
                           const std::string& where) {
  volume.validate(where);
  SkeletonStats stats;
  return prepareAndThin(volume, options, stats, where);
}

Skeleton skeletonFromVolume(const VoxelVolume& volume, const SkeletonOptions& options,
                            SkeletonStats* out, const std::string& where) {
  volume.validate(where);
  SkeletonStats stats;
  stats.volume_voxels = volume.insideCount();
  Skeleton s;
  if (stats.volume_voxels == 0) {
    s.valid = false;
    if (out) *out = stats;
    return s;
  }
  const ThinResult t = prepareAndThin(volume, options, stats, where);
  Stopwatch graph_clock;
  s = buildSkeleton(t, options.graph, &stats.graph);
  stats.graph_ms = graph_clock.seconds() * 1e3;
  stats.parts = int(s.parts.size());
  for (const auto& n : s.nodes) {
    stats.endpoints += n.kind == SkeletonNode::Kind::kEndpoint;
    stats.junctions += n.kind == SkeletonNode::Kind::kJunction;
  }
  if (out) *out = stats;
  return s;
}

Skeleton skeletonFromVdbStream(const std::vector<uint8_t>& bytes, const SkeletonOptions& options,
                               SkeletonStats* stats, const std::string& where) {
  return skeletonFromVolume(volumeFromVdbStream(bytes, where), options, stats, where);
}

}  // namespace mugen::skeleton
