#include "preprocess/skeleton/voxel_volume.h"

#include <cmath>
#include <deque>

#include "core/error.h"

namespace mugen::skeleton {

VoxelVolume::VoxelVolume(int nx, int ny, int nz, double voxel, Eigen::Vector3d world_origin_)
    : dims{nx, ny, nz}, voxel_size(voxel), world_origin(world_origin_) {
  MUGEN_CHECK(nx > 0 && ny > 0 && nz > 0, "voxel volume",
              "box dimensions must be positive, got " << nx << "x" << ny << "x" << nz);
  inside.assign(size(), 0);
}

Eigen::Vector3f VoxelVolume::worldPosition(size_t idx) const {
  const auto c = coords(idx);
  return (world_origin + voxel_size * Eigen::Vector3d(origin_ijk[0] + c[0], origin_ijk[1] + c[1],
                                                      origin_ijk[2] + c[2]))
      .cast<float>();
}

size_t VoxelVolume::insideCount() const {
  size_t n = 0;
  for (uint8_t b : inside) n += b != 0;
  return n;
}

void VoxelVolume::validate(const std::string& where) const {
  MUGEN_CHECK(dims[0] > 0 && dims[1] > 0 && dims[2] > 0, where,
              "voxel box dimensions must be positive, got " << dims[0] << "x" << dims[1] << "x"
                                                            << dims[2]);
  MUGEN_CHECK(inside.size() == size(), where,
              "voxel box " << dims[0] << "x" << dims[1] << "x" << dims[2] << " needs " << size()
                           << " occupancy entries, has " << inside.size());
  MUGEN_CHECK(std::isfinite(voxel_size) && voxel_size > 0, where,
              "voxel size must be positive and finite, got " << voxel_size);
}

VoxelVolume padded(const VoxelVolume& v, int margin) {
  VoxelVolume out(v.dims[0] + 2 * margin, v.dims[1] + 2 * margin, v.dims[2] + 2 * margin,
                  v.voxel_size, v.world_origin);
  for (int a = 0; a < 3; ++a) out.origin_ijk[a] = v.origin_ijk[a] - margin;
  for (int k = 0; k < v.dims[2]; ++k)
    for (int j = 0; j < v.dims[1]; ++j) {
      const uint8_t* src = &v.inside[v.index(0, j, k)];
      std::copy(src, src + v.dims[0], &out.inside[out.index(margin, j + margin, k + margin)]);
    }
  return out;
}

int countComponents26(const VoxelVolume& v, std::vector<int>* labels_out) {
  std::vector<int> labels(v.size(), -1);
  int n = 0;
  std::vector<size_t> stack;
  for (size_t s = 0; s < v.size(); ++s) {
    if (!v.inside[s] || labels[s] >= 0) continue;
    labels[s] = n;
    stack.push_back(s);
    while (!stack.empty()) {
      const size_t c = stack.back();
      stack.pop_back();
      const auto p = v.coords(c);
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int i = p[0] + dx, j = p[1] + dy, k = p[2] + dz;
            if (!v.contains(i, j, k)) continue;
            const size_t q = v.index(i, j, k);
            if (v.inside[q] && labels[q] < 0) {
              labels[q] = n;
              stack.push_back(q);
            }
          }
    }
    ++n;
  }
  if (labels_out) *labels_out = std::move(labels);
  return n;
}

size_t fillCavities(VoxelVolume& v) {
  // Outside voxels reachable from the box border through 6-steps are the true outside.
  std::vector<uint8_t> reach(v.size(), 0);
  std::deque<size_t> queue;
  auto seed = [&](int i, int j, int k) {
    const size_t q = v.index(i, j, k);
    if (!v.inside[q] && !reach[q]) {
      reach[q] = 1;
      queue.push_back(q);
    }
  };
  const auto& d = v.dims;
  for (int k = 0; k < d[2]; ++k)
    for (int j = 0; j < d[1]; ++j)
      for (int i = 0; i < d[0]; ++i)
        if (i == 0 || j == 0 || k == 0 || i == d[0] - 1 || j == d[1] - 1 || k == d[2] - 1)
          seed(i, j, k);
  static const int kSteps[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  while (!queue.empty()) {
    const size_t c = queue.front();
    queue.pop_front();
    const auto p = v.coords(c);
    for (const auto& s : kSteps) {
      const int i = p[0] + s[0], j = p[1] + s[1], k = p[2] + s[2];
      if (v.contains(i, j, k)) seed(i, j, k);
    }
  }
  size_t filled = 0;
  for (size_t q = 0; q < v.size(); ++q)
    if (!v.inside[q] && !reach[q]) {
      v.inside[q] = 1;
      ++filled;
    }
  return filled;
}

}  // namespace mugen::skeleton
