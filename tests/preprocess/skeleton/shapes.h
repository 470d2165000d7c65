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

namespace mugen::skeleton::test {

// A standing person 1.8 m tall made of capsules (metres, +Z up, feet on the floor, facing +Y),
// drawn at `voxel` metres per voxel into a box that holds it with a margin. For tests and
// benchmarks that need a body-shaped volume without the virtual studio.
inline VoxelVolume mannequin(double voxel) {
  const Eigen::Vector3d lo(-0.75, -0.25, 0.0), hi(0.75, 0.35, 1.85);
  const Eigen::Vector3d size = (hi - lo) / voxel;
  VoxelVolume v(int(size.x()) + 1, int(size.y()) + 1, int(size.z()) + 1, voxel);
  v.world_origin = lo;
  auto cap = [&](Eigen::Vector3d a, Eigen::Vector3d b, double r) {
    drawCapsule(v, (a - lo) / voxel, (b - lo) / voxel, r / voxel);
  };
  cap({0, 0, 1.00}, {0, 0, 1.38}, 0.13);     // torso
  cap({0, 0, 1.45}, {0, 0, 1.55}, 0.05);     // neck
  cap({0, 0.01, 1.63}, {0, 0.01, 1.70}, 0.095);  // head
  for (int s : {-1, 1}) {
    const Eigen::Vector3d shoulder(s * 0.19, 0, 1.44), elbow(s * 0.42, 0.02, 1.24),
        wrist(s * 0.58, 0.10, 1.05), hand(s * 0.64, 0.14, 0.97);
    cap({s * 0.05, 0, 1.42}, shoulder, 0.055);
    cap(shoulder, elbow, 0.045);
    cap(elbow, wrist, 0.035);
    cap(wrist, hand, 0.025);
    const Eigen::Vector3d hip(s * 0.10, 0, 0.93), knee(s * 0.12, 0.03, 0.50),
        ankle(s * 0.13, 0, 0.08), toe(s * 0.14, 0.18, 0.035);
    cap(hip, knee, 0.075);
    cap(knee, ankle, 0.05);
    cap(ankle, toe, 0.035);
  }
  return v;
}

}  // namespace mugen::skeleton::test
