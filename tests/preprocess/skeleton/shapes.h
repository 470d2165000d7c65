// Synthetic volumes for the skeleton tests and benchmark: capsules (sphere-swept segments),
// balls, tori, drawn into a VoxelVolume in voxel units.
#pragma once

#include <Eigen/Core>
#include <cmath>

#include "preprocess/skeleton/voxel_volume.h"

namespace mugen::skeleton::test {

inline double segmentDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                              const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (p - (a + t * ab)).norm();
}

// Sets every voxel within `radius` (voxels) of segment a-b (voxel coordinates) to `value`.
inline void drawCapsule(VoxelVolume& v, Eigen::Vector3d a, Eigen::Vector3d b, double radius,
                        uint8_t value = 1) {
  const Eigen::Vector3d lo = a.cwiseMin(b).array() - radius - 1;
  const Eigen::Vector3d hi = a.cwiseMax(b).array() + radius + 1;
  for (int k = std::max(0, int(lo.z())); k <= std::min(v.dims[2] - 1, int(hi.z())); ++k)
    for (int j = std::max(0, int(lo.y())); j <= std::min(v.dims[1] - 1, int(hi.y())); ++j)
      for (int i = std::max(0, int(lo.x())); i <= std::min(v.dims[0] - 1, int(hi.x())); ++i)
        if (segmentDistance(Eigen::Vector3d(i, j, k), a, b) <= radius) v.set(i, j, k, value);
}

inline void drawBall(VoxelVolume& v, Eigen::Vector3d c, double radius, uint8_t value = 1) {
  drawCapsule(v, c, c + Eigen::Vector3d(1e-6, 0, 0), radius, value);
}

// Torus around the z axis through c: major radius R, tube radius r (voxels).
inline void drawTorus(VoxelVolume& v, Eigen::Vector3d c, double R, double r) {
  for (int k = 0; k < v.dims[2]; ++k)
    for (int j = 0; j < v.dims[1]; ++j)
      for (int i = 0; i < v.dims[0]; ++i) {
        const Eigen::Vector3d p = Eigen::Vector3d(i, j, k) - c;
        const double q = std::hypot(p.x(), p.y()) - R;
        if (q * q + p.z() * p.z() <= r * r) v.set(i, j, k, 1);
      }
}

}  // namespace mugen::skeleton::test
