// Nearest-point queries over a fixed point set, bucketed on a uniform grid. The transition
// builder asks tens of thousands of nearest-vertex questions per edge of the motion graph; a
// brute-force scan of a 40 k-vertex hull for each is far too slow.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <unordered_map>
#include <vector>

namespace mugen::transition {

class PointGrid {
 public:
  // Indexes points[id] for every id in `ids` (all points when `ids` is empty is NOT implied:
  // pass them). `cell` in metres, > 0.
  PointGrid(const std::vector<Eigen::Vector3f>& points, const std::vector<uint32_t>& ids, float cell);
  // All of `points`.
  PointGrid(const std::vector<Eigen::Vector3f>& points, float cell);

  bool empty() const { return count_ == 0; }
  size_t size() const { return count_; }

  // The indexed id nearest to q, or -1 when the grid is empty; *dist2 (optional) gets the squared
  // distance. Exact: rings of cells are searched until no unsearched cell can hold a nearer point.
  int64_t nearest(const Eigen::Vector3f& q, float* dist2 = nullptr) const;
  // The nearest id that `accept` takes (-1 when it takes none).
  int64_t nearest(const Eigen::Vector3f& q, const std::function<bool(uint32_t)>& accept,
                  float* dist2 = nullptr) const;

 private:
  void build(const std::vector<uint32_t>& ids);
  int64_t key(int x, int y, int z) const;

  const std::vector<Eigen::Vector3f>& points_;
  float cell_;
  size_t count_ = 0;
  Eigen::Vector3i lo_, hi_;  // occupied cell range
  std::unordered_map<int64_t, std::vector<uint32_t>> cells_;
};

}  // namespace mugen::transition
