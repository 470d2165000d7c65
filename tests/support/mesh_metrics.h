// Test helpers for measuring meshes: mean edge length, and a mesh moved by a transition's
// alignment.
#pragma once

#include <Eigen/Geometry>

#include "core/graph.h"
#include "core/mesh.h"

namespace mugen::test {

// Mean length of the triangles' edges (each edge counted once per triangle); 0 without triangles.
inline double meanEdge(const Mesh& m) {
  double s = 0;
  for (const auto& t : m.triangles)
    for (int e = 0; e < 3; ++e) s += (m.positions[t[e]] - m.positions[t[(e + 1) % 3]]).norm();
  return m.triangles.empty() ? 0 : s / (3.0 * m.triangles.size());
}

// m in the transition's source frame: turned by its yaw about +Z, then moved by its translation.
inline Mesh aligned(const Mesh& m, const Transition& t) {
  Mesh o = m;
  const Eigen::Matrix3f r = Eigen::AngleAxisf(static_cast<float>(t.yaw), Eigen::Vector3f::UnitZ()).toRotationMatrix();
  for (auto& p : o.positions) p = r * p + t.translation.cast<float>();
  return o;
}

}  // namespace mugen::test
