#include "preprocess/transition/half_turn.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/graph.h"
#include "preprocess/transition/point_grid.h"

namespace mugen::transition {

namespace {

Eigen::Vector3f chromaticity(const Rgb& c) {
  const float sum = static_cast<float>(c[0]) + c[1] + c[2];
  if (sum <= 0) return Eigen::Vector3f::Constant(1.0f / 3);
  return Eigen::Vector3f(c[0], c[1], c[2]) / sum;
}

// Mean nearest-vertex distance and chromaticity difference from samples of `from` (mapped into
// `to`'s coordinates by `to_from`) to the vertices of `to`.
void oneWay(const Mesh& from, const Mesh& to, const PointGrid& grid, const Eigen::Affine3f& to_from,
            int samples, double* geometry, double* chroma, double* count) {
  const size_t n = from.positions.size();
  const size_t stride = std::max<size_t>(1, n / std::max(1, samples));
  const bool colours = from.colors.size() == n && to.colors.size() == to.positions.size();
  for (size_t i = 0; i < n; i += stride) {
    float d2 = 0;
    const int64_t j = grid.nearest(to_from * from.positions[i], &d2);
    if (j < 0) continue;
    *geometry += std::sqrt(d2);
    if (colours) *chroma += (chromaticity(from.colors[i]) - chromaticity(to.colors[j])).norm();
    *count += 1;
  }
}

}  // namespace

SurfaceDistance surfaceDistance(const Mesh& source, const Mesh& target, double yaw,
                                const Eigen::Vector3d& translation, const SurfaceDistanceOptions& options) {
  MUGEN_CHECK(!source.positions.empty() && !target.positions.empty(), "surface distance",
              "a mesh is empty (" << source.positions.size() << " and " << target.positions.size() << " vertices)");
  const Eigen::Affine3f source_from_target(sourceFromTarget(yaw, translation).matrix().cast<float>());
  constexpr float kCell = 0.02f;
  const PointGrid source_grid(source.positions, kCell), target_grid(target.positions, kCell);
  double geometry = 0, chroma = 0, count = 0;
  oneWay(source, target, target_grid, source_from_target.inverse(), options.samples, &geometry, &chroma, &count);
  oneWay(target, source, source_grid, source_from_target, options.samples, &geometry, &chroma, &count);
  SurfaceDistance d;
  if (count <= 0) return d;
  d.geometry_m = geometry / count;
  d.chroma = chroma / count;
  d.score = d.geometry_m + options.colour_weight * d.chroma;
  return d;
}

}  // namespace mugen::transition
