// Exact point-to-surface distances for comparing a reconstruction with its ground truth: the
// triangles are bucketed in a uniform grid and a query searches shells of cells outwards until
// no nearer triangle can exist.
#pragma once

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>
#include <vector>

#include "core/mesh.h"

namespace mugen::test {

struct SurfacePoint {
  double distance = std::numeric_limits<double>::infinity();
  size_t triangle = 0;
  Eigen::Vector3d bary = Eigen::Vector3d::Zero();  // of the closest point in that triangle
};

// Closest point on triangle abc to p (Ericson, Real-Time Collision Detection, 5.1.5), as
// barycentric weights.
inline Eigen::Vector3d closestBarycentric(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                          const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return {1, 0, 0};
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return {0, 1, 0};
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double v = d1 / (d1 - d3);
    return {1 - v, v, 0};
  }
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return {0, 0, 1};
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double w = d2 / (d2 - d6);
    return {1 - w, 0, w};
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return {0, 1 - w, w};
  }
  const double denom = 1 / (va + vb + vc);
  const double v = vb * denom, w = vc * denom;
  return {1 - v - w, v, w};
}

class NearestSurface {
 public:
  NearestSurface(const Mesh& mesh, double cell) : mesh_(mesh), cell_(cell) {
    for (size_t t = 0; t < mesh.triangles.size(); ++t) {
      Eigen::AlignedBox3d box;
      for (uint32_t v : mesh.triangles[t]) box.extend(mesh.positions[v].cast<double>());
      const Eigen::Vector3i lo = key(box.min()), hi = key(box.max());
      for (int z = lo.z(); z <= hi.z(); ++z)
        for (int y = lo.y(); y <= hi.y(); ++y)
          for (int x = lo.x(); x <= hi.x(); ++x) cells_[hash({x, y, z})].push_back(t);
      bounds_.extend(box);
    }
  }

  SurfacePoint query(const Eigen::Vector3d& p) const {
    SurfacePoint best;
    const Eigen::Vector3i k = key(p);
    // Shell r covers everything within r * cell of p; stop when the best is nearer than that.
    const double far = (bounds_.exteriorDistance(p) + bounds_.diagonal().norm()) / cell_ + 2;
    for (int r = 0; r <= far; ++r) {
      for (int z = -r; z <= r; ++z)
        for (int y = -r; y <= r; ++y)
          for (int x = -r; x <= r; ++x) {
            if (std::max({std::abs(x), std::abs(y), std::abs(z)}) != r) continue;
            auto it = cells_.find(hash({k.x() + x, k.y() + y, k.z() + z}));
            if (it == cells_.end()) continue;
            for (size_t t : it->second) {
              const auto& tri = mesh_.triangles[t];
              const Eigen::Vector3d a = mesh_.positions[tri[0]].cast<double>();
              const Eigen::Vector3d b = mesh_.positions[tri[1]].cast<double>();
              const Eigen::Vector3d c = mesh_.positions[tri[2]].cast<double>();
              const Eigen::Vector3d w = closestBarycentric(p, a, b, c);
              const double d = (w.x() * a + w.y() * b + w.z() * c - p).norm();
              if (d < best.distance) best = {d, t, w};
            }
          }
      if (best.distance <= r * cell_) break;
    }
    return best;
  }

  // The colour of the surface at a query's point (vertex colours interpolated).
  Eigen::Vector3d colourAt(const SurfacePoint& s) const {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int i = 0; i < 3; ++i) {
      const Rgb& v = mesh_.colors[mesh_.triangles[s.triangle][i]];
      c += s.bary[i] * Eigen::Vector3d(v[0], v[1], v[2]);
    }
    return c;
  }

 private:
  Eigen::Vector3i key(const Eigen::Vector3d& p) const {
    return Eigen::Vector3i(static_cast<int>(std::floor(p.x() / cell_)),
                           static_cast<int>(std::floor(p.y() / cell_)),
                           static_cast<int>(std::floor(p.z() / cell_)));
  }
  static uint64_t hash(const Eigen::Vector3i& k) {
    return (static_cast<uint64_t>(k.x() + (1 << 20)) << 42) ^
           (static_cast<uint64_t>(k.y() + (1 << 20)) << 21) ^ static_cast<uint64_t>(k.z() + (1 << 20));
  }

  const Mesh& mesh_;
  double cell_;
  Eigen::AlignedBox3d bounds_;
  std::unordered_map<uint64_t, std::vector<size_t>> cells_;
};

// Points spread over a mesh's surface by area (deterministic: a fixed-seed LCG).
inline std::vector<Eigen::Vector3d> sampleSurface(const Mesh& mesh, size_t n) {
  std::vector<double> cum;
  double total = 0;
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d a = mesh.positions[t[0]].cast<double>();
    total += 0.5 * (mesh.positions[t[1]].cast<double>() - a)
                       .cross(mesh.positions[t[2]].cast<double>() - a)
                       .norm();
    cum.push_back(total);
  }
  uint64_t state = 12345;
  auto uniform = [&] {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(state >> 11) / static_cast<double>(1ULL << 53);
  };
  std::vector<Eigen::Vector3d> out;
  for (size_t i = 0; i < n; ++i) {
    const size_t t = std::lower_bound(cum.begin(), cum.end(), uniform() * total) - cum.begin();
    const auto& tri = mesh.triangles[std::min(t, mesh.triangles.size() - 1)];
    double u = uniform(), v = uniform();
    if (u + v > 1) u = 1 - u, v = 1 - v;
    out.push_back(mesh.positions[tri[0]].cast<double>() * (1 - u - v) +
                  mesh.positions[tri[1]].cast<double>() * u + mesh.positions[tri[2]].cast<double>() * v);
  }
  return out;
}

}  // namespace mugen::test
