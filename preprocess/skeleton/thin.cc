#include "preprocess/skeleton/thin.h"

#include <algorithm>
#include <bit>
#include <cmath>

#include "core/error.h"
#include "preprocess/skeleton/distance.h"
#include "preprocess/skeleton/topology.h"

namespace mugen::skeleton {

ThinResult thin(const VoxelVolume& input, const ThinOptions& options, const std::string& where) {
  input.validate(where);
  MUGEN_CHECK(std::isfinite(options.min_tip_radius_voxels) && options.min_tip_radius_voxels >= 0,
              where, "min_tip_radius_voxels must be >= 0, got " << options.min_tip_radius_voxels);
  ThinResult r;
  // The one-voxel margin keeps every 3x3x3 neighbourhood inside the box.
  r.skeleton = padded(input, 1);
  VoxelVolume& v = r.skeleton;
  r.input_voxels = v.insideCount();
  if (options.fill_cavities) r.cavity_voxels_filled = fillCavities(v);
  r.squared_distance = squaredDistanceTransform(v);
  const std::vector<uint32_t>& dt2 = r.squared_distance;

  const int64_t sx = 1, sy = v.dims[0], sz = int64_t(v.dims[0]) * v.dims[1];
  int64_t off[26];
  for (int n = 0; n < 26; ++n)
    off[n] = kNeighbourOffsets[n][0] * sx + kNeighbourOffsets[n][1] * sy +
             kNeighbourOffsets[n][2] * sz;
  const int64_t face[6] = {-sx, sx, -sy, sy, -sz, sz};
  const uint32_t min_tip_dt2 =
      uint32_t(std::ceil(options.min_tip_radius_voxels * options.min_tip_radius_voxels));

  MUGEN_CHECK(v.size() < (size_t(1) << 32), where,
              "the voxel box " << v.dims[0] << "x" << v.dims[1] << "x" << v.dims[2]
                               << " has more than 2^32 voxels");
  // One byte of state per voxel keeps the flags a neighbourhood visit needs in the same cache
  // lines (the thinning is bound by memory access, not by the topology tests).
  enum : uint8_t { kAlive = 1, kQueued = 2, kTouched = 4 };
  std::vector<uint8_t> state(v.size());
  for (size_t c = 0; c < v.size(); ++c) state[c] = v.inside[c] ? kAlive : 0;
  uint8_t* st = state.data();
  auto neighbourMask = [&](size_t c) {
    uint32_t m = 0;
    for (int n = 0; n < 26; ++n) m |= uint32_t(st[c + off[n]] & kAlive) << n;
    return m;
  };
  auto removable = [&](size_t c) {
    const uint32_t m = neighbourMask(c);
    if (std::popcount(m) == 1 && dt2[c] >= min_tip_dt2) return false;  // a curve's tip
    return isSimple(m);
  };

  uint32_t max_level = 0;
  for (size_t c = 0; c < v.size(); ++c)
    if (st[c]) max_level = std::max(max_level, dt2[c]);
  // buckets[L]: voxels waiting to be examined at distance level L.
  std::vector<std::vector<uint32_t>> buckets(size_t(max_level) + 1);
  for (size_t c = 0; c < v.size(); ++c) {
    if (!(st[c] & kAlive)) continue;
    bool border = false;
    for (int f = 0; f < 6 && !border; ++f) border = !(st[c + face[f]] & kAlive);
    if (border) {
      st[c] |= kQueued;
      buckets[dt2[c]].push_back(uint32_t(c));
    }
  }

  // kTouched: the neighbourhood changed during the current sub-pass, so the voxel's
  // removability must be checked again before it is removed.
  std::vector<uint32_t> current, candidates, touched_list;
  for (uint32_t level = 0; level <= max_level; ++level) {
    while (!buckets[level].empty()) {
      current.swap(buckets[level]);
      buckets[level].clear();
      std::sort(current.begin(), current.end());  // memory order; also fixes the visiting order
      for (uint32_t c : current) st[c] &= ~kQueued;
      for (int f = 0; f < 6; ++f) {
        // Collect first, then re-check one by one: a sub-pass removes one layer facing
        // direction f, not a whole run of voxels in scan order.
        candidates.clear();
        for (uint32_t c : current)
          if ((st[c] & kAlive) && !(st[c + face[f]] & kAlive) && removable(c))
            candidates.push_back(c);
        for (uint32_t c : candidates) {
          if ((st[c] & kTouched) && !removable(c)) continue;
          st[c] &= ~kAlive;
          ++r.removed;
          for (int n = 0; n < 26; ++n) {
            const size_t q = c + off[n];
            const uint8_t s = st[q];
            if (!(s & kTouched)) touched_list.push_back(uint32_t(q));
            if ((s & (kAlive | kQueued)) == kAlive) {
              buckets[std::max(level, dt2[q])].push_back(uint32_t(q));
              st[q] = s | kQueued | kTouched;
            } else {
              st[q] = s | kTouched;
            }
          }
        }
        for (uint32_t q : touched_list) st[q] &= ~kTouched;
        touched_list.clear();
      }
    }
  }
  for (size_t c = 0; c < v.size(); ++c) v.inside[c] = st[c] & kAlive;
  uint8_t* alive = v.inside.data();
  for (size_t c = 0; c < v.size(); ++c)
    if (alive[c]) r.voxels.push_back(c);
  return r;
}

}  // namespace mugen::skeleton
