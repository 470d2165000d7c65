#include "preprocess/skeleton/morphology.h"

#include <cmath>
#include <cstdint>
#include <vector>

#include "preprocess/skeleton/distance.h"

namespace mugen::skeleton {

size_t openByBall(VoxelVolume& v, double radius_voxels) {
  if (!(radius_voxels > 0)) return 0;
  // squaredDistanceTransform counts everything beyond the box as outside, which for the second
  // transform would mean "core": the margin keeps the box's edge farther than the radius.
  const double r2 = radius_voxels * radius_voxels;
  const int m = int(std::ceil(radius_voxels)) + 1;
  VoxelVolume p = padded(v, m);
  const std::vector<uint32_t> to_outside = squaredDistanceTransform(p);
  // The erosion: voxels whose ball of the radius lies inside. Its complement is what the second
  // transform measures from.
  VoxelVolume not_core = p;
  size_t core = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    const bool deep = p.inside[i] && double(to_outside[i]) > r2;
    not_core.inside[i] = !deep;
    core += deep;
  }
  size_t removed = 0;
  if (core == 0) {
    // Nothing is as thick as the ball: the opening would erase the body. Keep it as it is.
    return 0;
  }
  const std::vector<uint32_t> to_core = squaredDistanceTransform(not_core);
  for (int k = 0; k < v.dims[2]; ++k)
    for (int j = 0; j < v.dims[1]; ++j)
      for (int i = 0; i < v.dims[0]; ++i) {
        const size_t c = v.index(i, j, k), q = p.index(i + m, j + m, k + m);
        if (v.inside[c] && not_core.inside[q] && double(to_core[q]) > r2) {
          v.inside[c] = 0;
          ++removed;
        }
      }
  return removed;
}

size_t restoreErasedLimbs(const VoxelVolume& before, VoxelVolume& opened, double radius_voxels,
                          size_t min_voxels) {
  VoxelVolume pieces = before;
  openByBall(pieces, 0.5 * radius_voxels);
  for (size_t i = 0; i < pieces.size(); ++i) pieces.inside[i] &= !opened.inside[i];
  std::vector<int> labels;
  const int n = countComponents26(pieces, &labels);
  std::vector<size_t> sizes(n, 0);
  std::vector<uint8_t> touches(n, 0);
  for (size_t c = 0; c < pieces.size(); ++c) {
    const int l = labels[c];
    if (l < 0) continue;
    ++sizes[l];
    if (touches[l]) continue;
    const auto [i, j, k] = pieces.coords(c);
    for (int dk = -1; dk <= 1 && !touches[l]; ++dk)
      for (int dj = -1; dj <= 1 && !touches[l]; ++dj)
        for (int di = -1; di <= 1 && !touches[l]; ++di)
          touches[l] = opened.at(i + di, j + dj, k + dk);
  }
  size_t added = 0;
  for (size_t c = 0; c < pieces.size(); ++c) {
    const int l = labels[c];
    if (l >= 0 && touches[l] && sizes[l] >= min_voxels) opened.inside[c] = 1, ++added;
  }
  return added;
}

VoxelVolume downsampled(const VoxelVolume& v, int f) {
  if (f <= 1) return v;
  const int nx = (v.dims[0] + f - 1) / f, ny = (v.dims[1] + f - 1) / f, nz = (v.dims[2] + f - 1) / f;
  VoxelVolume out(nx, ny, nz, v.voxel_size * f);
  out.origin_ijk = {0, 0, 0};
  out.world_origin =
      v.world_origin + v.voxel_size * (Eigen::Vector3d(v.origin_ijk[0], v.origin_ijk[1], v.origin_ijk[2]) +
                                       Eigen::Vector3d::Constant(0.5 * (f - 1)));
  std::vector<uint16_t> count(out.size(), 0);
  for (int k = 0; k < v.dims[2]; ++k)
    for (int j = 0; j < v.dims[1]; ++j) {
      const uint8_t* row = &v.inside[v.index(0, j, k)];
      uint16_t* dst = &count[out.index(0, j / f, k / f)];
      for (int i = 0; i < v.dims[0]; ++i) dst[i / f] += row[i];
    }
  const int half = (f * f * f + 1) / 2;
  for (size_t c = 0; c < out.size(); ++c) out.inside[c] = count[c] >= half;
  return out;
}

}  // namespace mugen::skeleton
