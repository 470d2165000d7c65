#include "preprocess/transition/refine.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_map>

#include "core/error.h"

namespace mugen::transition {

std::vector<EdgeSplit> planSplits(const Mesh& m, size_t count) {
  struct HalfEdge {
    uint32_t tri;
    uint8_t corner;
  };
  // Each undirected edge's half-edges, keyed by its (lower, higher) vertex pair.
  std::unordered_map<uint64_t, std::vector<HalfEdge>> edges;
  edges.reserve(m.triangles.size() * 2);
  for (uint32_t t = 0; t < m.triangles.size(); ++t)
    for (uint8_t c = 0; c < 3; ++c) {
      const uint32_t a = m.triangles[t][c], b = m.triangles[t][(c + 1) % 3];
      edges[(uint64_t{std::min(a, b)} << 32) | std::max(a, b)].push_back({t, c});
    }
  struct Candidate {
    float length;
    EdgeSplit split;
  };
  std::vector<Candidate> candidates;
  for (const auto& [key, h] : edges) {
    if (h.size() != 2) continue;  // a boundary or non-manifold edge: not split
    const Triangle& t0 = m.triangles[h[0].tri];
    const Triangle& t1 = m.triangles[h[1].tri];
    // The two triangles must run the edge in opposite directions (consistent winding).
    if (t0[h[0].corner] != t1[(h[1].corner + 1) % 3]) continue;
    const uint32_t a = t0[h[0].corner], b = t0[(h[0].corner + 1) % 3];
    candidates.push_back({(m.positions[a] - m.positions[b]).norm(), {h[0].tri, h[1].tri, h[0].corner, h[1].corner}});
  }
  // Longest first; ties by triangle so that the plan does not depend on the hash map's order.
  std::sort(candidates.begin(), candidates.end(), [](const Candidate& x, const Candidate& y) {
    if (x.length != y.length) return x.length > y.length;
    if (x.split.first != y.split.first) return x.split.first < y.split.first;
    return x.split.first_corner < y.split.first_corner;
  });
  std::vector<uint8_t> used(m.triangles.size(), 0);
  std::vector<EdgeSplit> out;
  for (const Candidate& c : candidates) {
    if (out.size() >= count) break;
    if (used[c.split.first] || used[c.split.second]) continue;
    used[c.split.first] = used[c.split.second] = 1;
    out.push_back(c.split);
  }
  return out;
}

Mesh applySplits(const Mesh& m, const std::vector<EdgeSplit>& splits, size_t n) {
  MUGEN_CHECK(n <= splits.size(), "edge splits", n << " asked for, " << splits.size() << " planned");
  Mesh out = m;
  const bool colours = m.colors.size() == m.positions.size();
  out.positions.reserve(m.positions.size() + n);
  out.triangles.reserve(m.triangles.size() + 2 * n);
  for (size_t s = 0; s < n; ++s) {
    const EdgeSplit& e = splits[s];
    MUGEN_CHECK(e.first < m.triangles.size() && e.second < m.triangles.size(), "edge splits",
                "split " << s << " names triangle " << std::max(e.first, e.second) << " of " << m.triangles.size());
    const Triangle t0 = m.triangles[e.first], t1 = m.triangles[e.second];
    const uint32_t a = t0[e.first_corner], b = t0[(e.first_corner + 1) % 3], c = t0[(e.first_corner + 2) % 3];
    const uint32_t d = t1[(e.second_corner + 2) % 3];
    MUGEN_CHECK(t1[e.second_corner] == b && t1[(e.second_corner + 1) % 3] == a, "edge splits",
                "split " << s << ": triangles " << e.first << " and " << e.second << " do not share that edge");
    const uint32_t mid = static_cast<uint32_t>(out.positions.size());
    out.positions.push_back(0.5f * (m.positions[a] + m.positions[b]));
    if (colours) {
      Rgb col;
      for (int k = 0; k < 3; ++k) col[k] = static_cast<uint8_t>((m.colors[a][k] + m.colors[b][k] + 1) / 2);
      out.colors.push_back(col);
    }
    // (a, b, c) -> (a, mid, c), (mid, b, c); (b, a, d) -> (b, mid, d), (mid, a, d).
    out.triangles[e.first] = {a, mid, c};
    out.triangles.push_back({mid, b, c});
    out.triangles[e.second] = {b, mid, d};
    out.triangles.push_back({mid, a, d});
  }
  if (!m.normals.empty()) out.computeNormals();
  return out;
}

double meanEdgeLength(const std::vector<Triangle>& triangles, const std::vector<Eigen::Vector3f>& positions) {
  double sum = 0;
  for (const Triangle& t : triangles)
    for (int e = 0; e < 3; ++e) sum += (positions[t[e]] - positions[t[(e + 1) % 3]]).norm();
  return triangles.empty() ? 0 : sum / (3.0 * static_cast<double>(triangles.size()));
}

namespace {

// What split s adds to the sum of the triangles' edges: twice |mc| + |md|.
double splitAddition(const std::vector<Triangle>& triangles, const std::vector<Eigen::Vector3f>& positions,
                     const std::vector<EdgeSplit>& splits, size_t s) {
  const EdgeSplit& e = splits[s];
  MUGEN_CHECK(e.first < triangles.size() && e.second < triangles.size(), "edge splits",
              "split " << s << " names triangle " << std::max(e.first, e.second) << " of " << triangles.size());
  const Triangle& t0 = triangles[e.first];
  const Triangle& t1 = triangles[e.second];
  const Eigen::Vector3f mid = 0.5f * (positions[t0[e.first_corner]] + positions[t0[(e.first_corner + 1) % 3]]);
  return 2.0 * ((mid - positions[t0[(e.first_corner + 2) % 3]]).norm() +
                (mid - positions[t1[(e.second_corner + 2) % 3]]).norm());
}

}  // namespace

size_t splitsToMeanEdge(const std::vector<Triangle>& triangles, const std::vector<Eigen::Vector3f>& positions,
                        const std::vector<EdgeSplit>& splits, double target, double* reached) {
  double sum = meanEdgeLength(triangles, positions) * 3.0 * static_cast<double>(triangles.size());
  double edges = 3.0 * static_cast<double>(triangles.size());
  double best_mean = sum / std::max(edges, 1.0), best_gap = std::abs(best_mean - target);
  size_t best = 0;
  for (size_t s = 0; s < splits.size(); ++s) {
    sum += splitAddition(triangles, positions, splits, s);
    edges += 6;
    const double gap = std::abs(sum / edges - target);
    if (gap < best_gap) {
      best_gap = gap;
      best_mean = sum / edges;
      best = s + 1;
    } else if (sum / edges < target) {
      break;  // past it: splits only shorten the mean from here on (longest edges first)
    }
  }
  if (reached) *reached = best_mean;
  return best;
}

}  // namespace mugen::transition
