#include "preprocess/transition/point_grid.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "core/error.h"

namespace mugen::transition {

namespace {
Eigen::Vector3i cellOf(const Eigen::Vector3f& p, float cell) {
  return Eigen::Vector3i(static_cast<int>(std::floor(p.x() / cell)), static_cast<int>(std::floor(p.y() / cell)),
                         static_cast<int>(std::floor(p.z() / cell)));
}
}  // namespace

PointGrid::PointGrid(const std::vector<Eigen::Vector3f>& points, const std::vector<uint32_t>& ids, float cell)
    : points_(points), cell_(cell) {
  build(ids);
}

PointGrid::PointGrid(const std::vector<Eigen::Vector3f>& points, float cell) : points_(points), cell_(cell) {
  std::vector<uint32_t> ids(points.size());
  std::iota(ids.begin(), ids.end(), 0u);
  build(ids);
}

int64_t PointGrid::key(int x, int y, int z) const {
  // 21 bits per axis: +-1e6 cells, far beyond any studio at centimetre cells.
  auto u = [](int v) { return static_cast<int64_t>(v + (1 << 20)) & ((int64_t{1} << 21) - 1); };
  return (u(x) << 42) | (u(y) << 21) | u(z);
}

void PointGrid::build(const std::vector<uint32_t>& ids) {
  MUGEN_CHECK(cell_ > 0 && std::isfinite(cell_), "point grid", "cell size " << cell_ << " must be positive");
  lo_ = Eigen::Vector3i::Constant(std::numeric_limits<int>::max());
  hi_ = Eigen::Vector3i::Constant(std::numeric_limits<int>::min());
  for (uint32_t id : ids) {
    MUGEN_CHECK(id < points_.size(), "point grid", "id " << id << " of " << points_.size() << " points");
    const Eigen::Vector3i c = cellOf(points_[id], cell_);
    MUGEN_CHECK(c.cwiseAbs().maxCoeff() < (1 << 20), "point grid",
                "point " << id << " lies outside the indexable range");
    cells_[key(c.x(), c.y(), c.z())].push_back(id);
    lo_ = lo_.cwiseMin(c);
    hi_ = hi_.cwiseMax(c);
  }
  count_ = ids.size();
}

int64_t PointGrid::nearest(const Eigen::Vector3f& q, float* dist2) const {
  return nearest(q, nullptr, dist2);
}

int64_t PointGrid::nearest(const Eigen::Vector3f& q, const std::function<bool(uint32_t)>& accept,
                           float* dist2) const {
  if (count_ == 0) return -1;
  const Eigen::Vector3i c = cellOf(q, cell_);
  float best = std::numeric_limits<float>::max();
  int64_t best_id = -1;
  // Rings of Chebyshev radius r around q's cell, clamped to the occupied range. A point in ring
  // r + 1 or beyond is at least r * cell away, so the search stops once the best is within that.
  const int max_r = (c - lo_).cwiseAbs().cwiseMax((hi_ - c).cwiseAbs()).maxCoeff();
  for (int r = 0; r <= max_r; ++r) {
    const Eigen::Vector3i a = (c.array() - r).max(lo_.array()).matrix();
    const Eigen::Vector3i b = (c.array() + r).min(hi_.array()).matrix();
    for (int x = a.x(); x <= b.x(); ++x)
      for (int y = a.y(); y <= b.y(); ++y)
        for (int z = a.z(); z <= b.z(); ++z) {
          const int ring = std::max({std::abs(x - c.x()), std::abs(y - c.y()), std::abs(z - c.z())});
          if (ring != r) {
            // Inside the ring: jump z to the ring's far face when x and y are interior.
            if (std::abs(x - c.x()) < r && std::abs(y - c.y()) < r && z < c.z() + r) z = std::max(z, c.z() + r - 1);
            continue;
          }
          const auto it = cells_.find(key(x, y, z));
          if (it == cells_.end()) continue;
          for (uint32_t id : it->second) {
            const float d = (points_[id] - q).squaredNorm();
            if ((d < best || (d == best && id < best_id)) && (!accept || accept(id))) {
              best = d;
              best_id = id;
            }
          }
        }
    const float reach = static_cast<float>(r) * cell_;
    if (best_id >= 0 && best <= reach * reach) break;
  }
  if (dist2) *dist2 = best;
  return best_id;
}

}  // namespace mugen::transition
