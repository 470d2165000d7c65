#include "core/mesh.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/error.h"
#include "core/union_find.h"

namespace mugen {

void Mesh::computeNormals() {
  // Summing unnormalized face normals (|cross| = 2 * area) weights each face by its area.
  std::vector<Eigen::Vector3d> acc(positions.size(), Eigen::Vector3d::Zero());
  for (const Triangle& t : triangles) {
    const Eigen::Vector3d a = positions[t[0]].cast<double>();
    const Eigen::Vector3d b = positions[t[1]].cast<double>();
    const Eigen::Vector3d c = positions[t[2]].cast<double>();
    const Eigen::Vector3d n = (b - a).cross(c - a);
    for (uint32_t v : t) acc[v] += n;
  }
  normals.resize(positions.size());
  for (size_t i = 0; i < acc.size(); ++i) {
    const double len = acc[i].norm();
    // A vertex on no (or only degenerate) faces still needs a unit normal for shading.
    normals[i] = len > 0 ? Eigen::Vector3f((acc[i] / len).cast<float>()) : Eigen::Vector3f::UnitZ();
  }
}

namespace {

// The sum over the mesh's triangles of f(a, b, c), their corners in double precision.
template <typename F>
double sumOverTriangles(const Mesh& m, F&& f) {
  double sum = 0;
  for (const Triangle& t : m.triangles)
    sum += f(m.positions[t[0]].cast<double>(), m.positions[t[1]].cast<double>(), m.positions[t[2]].cast<double>());
  return sum;
}

}  // namespace

double Mesh::area() const {
  return sumOverTriangles(*this, [](const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
    return 0.5 * (b - a).cross(c - a).norm();
  });
}

double Mesh::signedVolume() const {
  // Divergence theorem: sum of signed tetrahedra against the origin.
  return sumOverTriangles(*this, [](const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
           return a.dot(b.cross(c));
         }) /
         6.0;
}

bool Mesh::isClosed() const {
  if (triangles.empty()) return false;
  // Directed edges grouped by their first vertex (compressed rows): closed when no directed edge
  // is used twice and every edge a->b has its twin b->a.
  const size_t n = positions.size();
  std::vector<uint32_t> offsets(n + 1, 0);
  for (const Triangle& t : triangles) {
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) return false;
    for (uint32_t v : t) {
      if (v >= n) return false;
      ++offsets[v + 1];
    }
  }
  for (size_t i = 0; i < n; ++i) offsets[i + 1] += offsets[i];
  std::vector<uint32_t> fill(offsets.begin(), offsets.end() - 1), to(offsets[n]);
  for (const Triangle& t : triangles)
    for (int k = 0; k < 3; ++k) to[fill[t[k]]++] = t[(k + 1) % 3];
  auto has = [&](uint32_t a, uint32_t b) {
    return std::find(to.begin() + offsets[a], to.begin() + offsets[a + 1], b) !=
           to.begin() + offsets[a + 1];
  };
  for (uint32_t a = 0; a < n; ++a)
    for (uint32_t e = offsets[a]; e < offsets[a + 1]; ++e) {
      const uint32_t b = to[e];
      if (std::find(to.begin() + e + 1, to.begin() + offsets[a + 1], b) !=
          to.begin() + offsets[a + 1])
        return false;  // edge used twice one way
      if (!has(b, a)) return false;  // boundary edge
    }
  return true;
}

int Mesh::connectedComponents(std::vector<int>* labels) const {
  const size_t n = positions.size();
  std::vector<uint32_t> parent(n);
  std::iota(parent.begin(), parent.end(), 0u);
  std::vector<char> used(n, 0);
  for (const Triangle& t : triangles) {
    for (uint32_t v : t) used[v] = 1;
    for (int k = 1; k < 3; ++k) {
      const uint32_t a = findRoot(parent, t[0]), b = findRoot(parent, t[k]);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
  }
  // Labels are numbered in order of each component's lowest vertex index, so they do not
  // depend on the triangle order.
  std::vector<int> root_label(n, -1);
  std::vector<int> out(n, -1);
  int count = 0;
  for (size_t v = 0; v < n; ++v) {
    if (!used[v]) continue;
    const uint32_t r = findRoot(parent, uint32_t(v));
    if (root_label[r] < 0) root_label[r] = count++;
    out[v] = root_label[r];
  }
  if (labels) *labels = std::move(out);
  return count;
}

Eigen::AlignedBox3f Mesh::bounds() const {
  Eigen::AlignedBox3f box;  // empty
  for (const auto& p : positions) box.extend(p);
  return box;
}

void Mesh::validate(const std::string& where) const {
  const size_t n = positions.size();
  MUGEN_CHECK(normals.empty() || normals.size() == n, where,
              "mesh has " << normals.size() << " normals for " << n << " vertices");
  MUGEN_CHECK(colors.empty() || colors.size() == n, where,
              "mesh has " << colors.size() << " colours for " << n << " vertices");
  MUGEN_CHECK(n <= 0xFFFFFFFFull, where, "mesh has more than 2^32-1 vertices");
  for (size_t i = 0; i < n; ++i)
    MUGEN_CHECK(positions[i].allFinite(), where,
                "vertex " << i << " has a non-finite position (" << positions[i].transpose()
                          << ")");
  for (size_t i = 0; i < normals.size(); ++i)
    MUGEN_CHECK(normals[i].allFinite(), where, "vertex " << i << " has a non-finite normal");
  for (size_t i = 0; i < triangles.size(); ++i)
    for (int k = 0; k < 3; ++k)
      MUGEN_CHECK(triangles[i][k] < n, where,
                  "triangle " << i << " vertex index " << triangles[i][k]
                              << " is out of range (mesh has " << n << " vertices)");
}

}  // namespace mugen
