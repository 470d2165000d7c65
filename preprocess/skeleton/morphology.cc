#include "preprocess/skeleton/morphology.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

namespace mugen::skeleton {

namespace {

// The lattice offsets within a ball, the centre left out: (di, dj, dk) with
// di² + dj² + dk² <= radius², and the largest |di| among them.
struct Ball {
  std::vector<std::array<int, 3>> offsets;
  int reach = 0;
};

Ball ballOf(double radius_voxels) {
  Ball b;
  const double r2 = radius_voxels * radius_voxels;
  b.reach = int(std::floor(radius_voxels));
  for (int dk = -b.reach; dk <= b.reach; ++dk)
    for (int dj = -b.reach; dj <= b.reach; ++dj)
      for (int di = -b.reach; di <= b.reach; ++di)
        if ((di || dj || dk) && double(di * di + dj * dj + dk * dk) <= r2)
          b.offsets.push_back({di, dj, dk});
  // Nearest first: most tests end at the first offset that decides them.
  std::sort(b.offsets.begin(), b.offsets.end(), [](const auto& x, const auto& y) {
    return x[0] * x[0] + x[1] * x[1] + x[2] * x[2] < y[0] * y[0] + y[1] * y[1] + y[2] * y[2];
  });
  return b;
}

// Opens `v` by `ball`: the erosion keeps the inside voxels whose every ball offset is inside
// (beyond the box is outside), the dilation keeps the inside voxels within the ball of a kept
// one. Equivalent to comparing exact squared distances with the radius², as both are lattice
// distances. Returns the voxels removed; nothing when no voxel is that deep.
size_t openWith(VoxelVolume& v, const Ball& ball) {
  const int nx = v.dims[0], ny = v.dims[1], nz = v.dims[2];
  const int r = ball.reach;
  std::vector<uint8_t> core(v.size(), 0);
  size_t cores = 0;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const size_t c = v.index(i, j, k);
        if (!v.inside[c]) continue;
        // Away from the box's faces the offsets stay inside it.
        const bool interior = i >= r && j >= r && k >= r && i < nx - r && j < ny - r && k < nz - r;
        bool deep = true;
        for (const auto& o : ball.offsets) {
          const bool in = interior ? v.inside[v.index(i + o[0], j + o[1], k + o[2])] != 0
                                   : v.at(i + o[0], j + o[1], k + o[2]) != 0;
          if (!in) {
            deep = false;
            break;
          }
        }
        core[c] = deep;
        cores += deep;
      }
  if (cores == 0) return 0;  // nothing is as thick as the ball: keep the body as it is
  size_t removed = 0;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const size_t c = v.index(i, j, k);
        if (!v.inside[c] || core[c]) continue;
        bool reached = false;
        for (const auto& o : ball.offsets) {
          const int a = i + o[0], b = j + o[1], d = k + o[2];
          if (a >= 0 && b >= 0 && d >= 0 && a < nx && b < ny && d < nz && core[v.index(a, b, d)]) {
            reached = true;
            break;
          }
        }
        if (!reached) {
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
  if (half) openWith(*half, ballOf(0.5 * radius_voxels));
  return openWith(v, ballOf(radius_voxels));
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
