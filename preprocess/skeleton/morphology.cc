#include "preprocess/skeleton/morphology.h"

#include <cmath>
#include <cstdint>
#include <vector>

#include "preprocess/skeleton/distance.h"

namespace mugen::skeleton {

namespace {

// Removes from `v` what a ball of `radius_voxels` cannot reach, given the squared distance to the
// outside of `v` padded by `m` voxels (p). Returns the voxels removed.
size_t openWith(VoxelVolume& v, const VoxelVolume& p, const std::vector<uint32_t>& to_outside,
                int m, double radius_voxels) {
  const double r2 = radius_voxels * radius_voxels;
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

}  // namespace

size_t openByBall(VoxelVolume& v, double radius_voxels, VoxelVolume* half) {
  if (half) *half = v;
  if (!(radius_voxels > 0)) return 0;
  // squaredDistanceTransform counts everything beyond the box as outside, which for the second
  // transform would mean "core": the margin keeps the box's edge farther than the radius.
  const int m = int(std::ceil(radius_voxels)) + 1;
  const VoxelVolume p = padded(v, m);
  const std::vector<uint32_t> to_outside = squaredDistanceTransform(p);
  if (half) openWith(*half, p, to_outside, m, 0.5 * radius_voxels);
  return openWith(v, p, to_outside, m, radius_voxels);
}

size_t restoreErasedLimbs(const VoxelVolume& half_opened, VoxelVolume& opened, size_t min_voxels) {
  VoxelVolume pieces = half_opened;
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
  // One coarse row at a time: the f x f fine rows under it summed into counts per fine column,
  // then f columns per coarse voxel.
  const int half = (f * f * f + 1) / 2;
  std::vector<uint16_t> column(size_t(nx) * f, 0);
  for (int ck = 0; ck < nz; ++ck)
    for (int cj = 0; cj < ny; ++cj) {
      std::fill(column.begin(), column.end(), 0);
      bool any = false;
      for (int k = ck * f; k < std::min(v.dims[2], (ck + 1) * f); ++k)
        for (int j = cj * f; j < std::min(v.dims[1], (cj + 1) * f); ++j) {
          const uint8_t* row = &v.inside[v.index(0, j, k)];
          for (int i = 0; i < v.dims[0]; ++i) column[i] += row[i];
          any = true;
        }
      if (!any) continue;
      uint8_t* dst = &out.inside[out.index(0, cj, ck)];
      for (int ci = 0; ci < nx; ++ci) {
        int sum = 0;
        for (int d = 0; d < f; ++d) sum += column[size_t(ci) * f + d];
        dst[ci] = sum >= half;
      }
    }
  return out;
}

}  // namespace mugen::skeleton
