// Test helper: the inside voxels of a closed mesh, for tests and benchmarks that thin a mesh
// without cameras (the built-in actor's own mesh, voxelised and thinned).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <vector>

#include "core/mesh.h"
#include "preprocess/skeleton/skeleton_from_volume.h"

namespace mugen::test {

// Inside voxels of a closed mesh: each column of voxel centres is crossed by the triangles above
// it; between alternate crossings is inside.
inline skeleton::VoxelVolume voxelise(const Mesh& mesh, double voxel) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
  for (const auto& p : mesh.positions) {
    lo = lo.cwiseMin(p.cast<double>());
    hi = hi.cwiseMax(p.cast<double>());
  }
  lo -= Eigen::Vector3d::Constant(3 * voxel);
  hi += Eigen::Vector3d::Constant(3 * voxel);
  const int nx = static_cast<int>(std::ceil((hi.x() - lo.x()) / voxel));
  const int ny = static_cast<int>(std::ceil((hi.y() - lo.y()) / voxel));
  const int nz = static_cast<int>(std::ceil((hi.z() - lo.z()) / voxel));
  skeleton::VoxelVolume v(nx, ny, nz, voxel, lo);
  std::vector<std::vector<double>> cross(static_cast<size_t>(nx) * ny);
  // Column centres nudged off the lattice so that no ray runs exactly through a mesh edge.
  const double eps = 1.234e-4;
  for (const Triangle& t : mesh.triangles) {
    const Eigen::Vector3d a = mesh.positions[t[0]].cast<double>(), b = mesh.positions[t[1]].cast<double>(),
                          c = mesh.positions[t[2]].cast<double>();
    const int i0 = std::max(0, static_cast<int>(std::floor((std::min({a.x(), b.x(), c.x()}) - lo.x()) / voxel)));
    const int i1 = std::min(nx - 1, static_cast<int>(std::ceil((std::max({a.x(), b.x(), c.x()}) - lo.x()) / voxel)));
    const int j0 = std::max(0, static_cast<int>(std::floor((std::min({a.y(), b.y(), c.y()}) - lo.y()) / voxel)));
    const int j1 = std::min(ny - 1, static_cast<int>(std::ceil((std::max({a.y(), b.y(), c.y()}) - lo.y()) / voxel)));
    const double det = (b.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (b.y() - a.y());
    if (std::abs(det) < 1e-14) continue;
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) {
        const double x = lo.x() + i * voxel + eps, y = lo.y() + j * voxel + eps;
        const double u = ((x - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (y - a.y())) / det;
        const double w = ((b.x() - a.x()) * (y - a.y()) - (x - a.x()) * (b.y() - a.y())) / det;
        if (u < 0 || w < 0 || u + w > 1) continue;
        cross[static_cast<size_t>(j) * nx + i].push_back(a.z() + u * (b.z() - a.z()) + w * (c.z() - a.z()));
      }
  }
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      auto& zs = cross[static_cast<size_t>(j) * nx + i];
      std::sort(zs.begin(), zs.end());
      for (size_t k = 0; k + 1 < zs.size(); k += 2)
        for (int z = 0; z < nz; ++z) {
          const double zc = lo.z() + z * voxel;
          if (zc >= zs[k] && zc < zs[k + 1]) v.set(i, j, z, 1);
        }
    }
  return v;
}

}  // namespace mugen::test
