#include "preprocess/skeleton/skeleton_graph.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <unordered_map>

#include "core/union_find.h"
#include "preprocess/skeleton/topology.h"

namespace mugen::skeleton {
namespace {

struct GNode {
  Eigen::Vector3f pos{0, 0, 0};
  float radius = 0;  // metres: distance to the outside, largest over the node's voxels
  int voxel_count = 0;
  bool alive = true;
};

struct GEdge {
  int a = -1, b = -1;
  std::vector<Eigen::Vector3f> inner;  // points strictly between a and b, in order a -> b
  bool alive = true;
  // Metres: the body's radius at the thinnest inner point (infinity without inner points).
  float min_radius = std::numeric_limits<float>::infinity();
};

class Graph {
 public:
  std::vector<GNode> nodes;
  std::vector<GEdge> edges;

  float length(const GEdge& e) const {
    float len = 0;
    Eigen::Vector3f prev = nodes[e.a].pos;
    for (const auto& p : e.inner) {
      len += (p - prev).norm();
      prev = p;
    }
    return len + (nodes[e.b].pos - prev).norm();
  }
  std::vector<int> degrees() const {
    std::vector<int> d(nodes.size(), 0);
    for (const auto& e : edges)
      if (e.alive) {
        ++d[e.a];
        ++d[e.b];
      }
    return d;
  }
  // Removes node n of degree 2 (not a lone loop's anchor) by joining its two parts.
  bool joinThrough(int n) {
    int e1 = -1, e2 = -1;
    for (int i = 0; i < int(edges.size()); ++i) {
      const GEdge& e = edges[i];
      if (!e.alive || (e.a != n && e.b != n)) continue;
      if (e.a == n && e.b == n) return false;  // a loop's anchor stays
      (e1 < 0 ? e1 : e2) = i;
    }
    if (e1 < 0 || e2 < 0) return false;
    GEdge& x = edges[e1];
    GEdge& y = edges[e2];
    // Orient x to end at n and y to start at n.
    if (x.a == n) {
      std::swap(x.a, x.b);
      std::reverse(x.inner.begin(), x.inner.end());
    }
    if (y.b == n) {
      std::swap(y.a, y.b);
      std::reverse(y.inner.begin(), y.inner.end());
    }
    x.inner.push_back(nodes[n].pos);
    x.inner.insert(x.inner.end(), y.inner.begin(), y.inner.end());
    x.min_radius = std::min({x.min_radius, y.min_radius, nodes[n].radius});
    x.b = y.b;
    y.alive = false;
    nodes[n].alive = false;
    return true;
  }
  void joinAllDegreeTwo() {
    const auto d = degrees();
    for (int n = 0; n < int(nodes.size()); ++n)
      if (nodes[n].alive && d[n] == 2) joinThrough(n);
  }
};

Graph traceVoxels(const ThinResult& t, GraphStats& stats) {
  const VoxelVolume& v = t.skeleton;
  const size_t n = t.voxels.size();
  std::unordered_map<size_t, int> id_of;
  id_of.reserve(n * 2);
  for (size_t i = 0; i < n; ++i) id_of[t.voxels[i]] = int(i);
  const int64_t sy = v.dims[0], sz = int64_t(v.dims[0]) * v.dims[1];
  std::vector<std::vector<int>> nbrs(n);
  for (size_t i = 0; i < n; ++i) {
    const size_t c = t.voxels[i];
    for (const auto& o : kNeighbourOffsets) {
      const auto it = id_of.find(c + o[0] + o[1] * sy + o[2] * sz);
      if (it != id_of.end()) nbrs[i].push_back(it->second);
    }
  }
  Graph g;
  std::vector<int> node_of(n, -1);
  std::vector<Eigen::Vector3f> pos(n);
  std::vector<float> radius(n);
  for (size_t i = 0; i < n; ++i) {
    pos[i] = v.worldPosition(t.voxels[i]);
    radius[i] = float(std::sqrt(double(t.squared_distance[t.voxels[i]])) * v.voxel_size);
  }
  auto newNode = [&](const std::vector<int>& members) {
    GNode node;
    for (int m : members) {
      node.pos += pos[m];
      node.radius = std::max(node.radius, radius[m]);
      node_of[m] = int(g.nodes.size());
    }
    node.pos /= float(members.size());
    node.voxel_count = int(members.size());
    g.nodes.push_back(node);
    return int(g.nodes.size()) - 1;
  };
  std::vector<std::vector<int>> members;
  for (size_t i = 0; i < n; ++i) {
    if (node_of[i] >= 0) continue;
    const size_t deg = nbrs[i].size();
    if (deg <= 1) {
      members.push_back({int(i)});
      newNode(members.back());
      deg == 1 ? ++stats.raw_endpoints : 0;
    } else if (deg >= 3) {
      // The 26-connected cluster of junction voxels around i is one junction.
      std::vector<int> cluster{int(i)};
      node_of[i] = -2;
      for (size_t k = 0; k < cluster.size(); ++k)
        for (int w : nbrs[cluster[k]])
          if (node_of[w] == -1 && nbrs[w].size() >= 3) {
            node_of[w] = -2;
            cluster.push_back(w);
          }
      std::sort(cluster.begin(), cluster.end());
      members.push_back(cluster);
      newNode(cluster);
      ++stats.raw_junctions;
    }
  }
  std::vector<uint8_t> visited(n, 0);
  // Walks from node voxel `from` into regular voxel `first` until a node voxel is reached.
  auto walk = [&](int start_node, int from, int first) {
    GEdge e;
    e.a = start_node;
    int prev = from, cur = first;
    while (node_of[cur] < 0) {
      visited[cur] = 1;
      e.inner.push_back(pos[cur]);
      e.min_radius = std::min(e.min_radius, radius[cur]);
      const auto& nb = nbrs[cur];
      const int next = nb[0] == prev ? nb[1] : nb[0];
      if (node_of[next] < 0 && visited[next]) return;  // closed on itself: cannot happen
      prev = cur;
      cur = next;
    }
    e.b = node_of[cur];
    if (e.b == e.a && e.inner.size() <= 2) return;  // a kink beside a junction, not a loop
    g.edges.push_back(std::move(e));
  };
  const int initial_nodes = int(g.nodes.size());
  for (int nd = 0; nd < initial_nodes; ++nd)
    for (int u : members[nd])
      for (int w : nbrs[u]) {
        if (node_of[w] == nd) continue;
        if (node_of[w] >= 0) {
          if (nd < node_of[w]) g.edges.push_back(GEdge{nd, node_of[w], {}, true});
        } else if (!visited[w]) {
          walk(nd, u, w);
        }
      }
  // Closed curves with no junction on them: anchor each at its first voxel.
  for (size_t i = 0; i < n; ++i) {
    if (node_of[i] >= 0 || visited[i]) continue;
    const int anchor = newNode({int(i)});
    visited[i] = 1;
    walk(anchor, int(i), nbrs[i][0]);
  }
  stats.raw_parts = int(g.edges.size());
  return g;
}

// The body's radius (metres) at a world point: the distance transform at its nearest voxel
// (0 outside the volume).
class RadiusField {
 public:
  explicit RadiusField(const ThinResult& t) : t_(t) {}
  float at(const Eigen::Vector3f& p) const {
    const VoxelVolume& v = t_.skeleton;
    const Eigen::Vector3d g = (p.cast<double>() - v.world_origin) / v.voxel_size;
    const int i = int(std::lround(g.x())) - v.origin_ijk[0];
    const int j = int(std::lround(g.y())) - v.origin_ijk[1];
    const int k = int(std::lround(g.z())) - v.origin_ijk[2];
    if (!v.contains(i, j, k)) return 0;
    return float(std::sqrt(double(t_.squared_distance[v.index(i, j, k)])) * v.voxel_size);
  }

 private:
  const ThinResult& t_;
};

float median(std::vector<float> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// Length of the shortest path from a to b over live parts other than `skip` (Dijkstra; the
// graphs have tens of nodes). Infinity when there is none.
float shortestPathAvoiding(const Graph& g, int a, int b, int skip) {
  const float inf = std::numeric_limits<float>::infinity();
  std::vector<float> dist(g.nodes.size(), inf);
  std::vector<uint8_t> done(g.nodes.size(), 0);
  dist[a] = 0;
  while (true) {
    int u = -1;
    for (int i = 0; i < int(dist.size()); ++i)
      if (!done[i] && dist[i] < inf && (u < 0 || dist[i] < dist[u])) u = i;
    if (u < 0 || u == b) break;
    done[u] = 1;
    for (int i = 0; i < int(g.edges.size()); ++i) {
      const GEdge& e = g.edges[i];
      if (!e.alive || i == skip || e.a == e.b || (e.a != u && e.b != u)) continue;
      const int w = e.a == u ? e.b : e.a;
      dist[w] = std::min(dist[w], dist[u] + g.length(e));
    }
  }
  return dist[b];
}

void simplify(Graph& g, const GraphOptions& o, GraphStats& stats) {
  g.joinAllDegreeTwo();
  while (true) {
    const auto deg = g.degrees();
    // A short spur is a limb where it ends above the highest junction (the head) or at the
    // bottom of the body (a foot below a thick knee in a deep crouch).
    float top_junction = -std::numeric_limits<float>::infinity();
    float bottom = std::numeric_limits<float>::infinity(), top = -bottom;
    for (int n = 0; n < int(g.nodes.size()); ++n) {
      if (!g.nodes[n].alive) continue;
      if (deg[n] >= 3) top_junction = std::max(top_junction, g.nodes[n].pos.z());
      bottom = std::min(bottom, g.nodes[n].pos.z());
      top = std::max(top, g.nodes[n].pos.z());
    }
    const float foot_level = bottom + float(o.short_limb_foot_fraction) * (top - bottom);
    // Per junction at the foot level: its longest spur that ends there (one_end_per_foot).
    std::vector<float> longest_foot_spur(g.nodes.size(), 0.f);
    if (o.one_end_per_foot)
      for (const GEdge& e : g.edges) {
        if (!e.alive || e.a == e.b || (deg[e.a] == 1) == (deg[e.b] == 1)) continue;
        const int tip = deg[e.a] == 1 ? e.a : e.b, junction = tip == e.a ? e.b : e.a;
        if (g.nodes[tip].pos.z() <= foot_level && g.nodes[junction].pos.z() <= foot_level)
          longest_foot_spur[junction] = std::max(longest_foot_spur[junction], g.length(e));
      }
    // The shortest candidate first, so that a later decision sees the earlier ones' result.
    int best = -1, kind = 0;
    float best_len = std::numeric_limits<float>::infinity();
    for (int i = 0; i < int(g.edges.size()); ++i) {
      const GEdge& e = g.edges[i];
      if (!e.alive) continue;
      const float len = g.length(e);
      if (len >= best_len) continue;
      if (e.a == e.b) {
        if (len < o.loop_ratio * g.nodes[e.a].radius) best = i, kind = 3, best_len = len;
        continue;
      }
      const bool a_tip = deg[e.a] == 1, b_tip = deg[e.b] == 1;
      if (a_tip != b_tip) {
        const int junction = a_tip ? e.b : e.a;
        const int tip = a_tip ? e.a : e.b;
        const float z = g.nodes[tip].pos.z();
        const bool second_foot_end = z <= foot_level && len < longest_foot_spur[junction];
        const float ratio = (z > top_junction || z <= foot_level) && !second_foot_end
                                ? float(o.spur_ratio)
                                : float(std::max(o.spur_ratio, o.short_limb_ratio));
        const float limit =
            std::max(ratio * g.nodes[junction].radius, float(o.min_spur_length));
        if (deg[junction] >= 3 && len < limit) best = i, kind = 1, best_len = len;
      } else if (!a_tip && !b_tip) {
        const float r = std::max(g.nodes[e.a].radius, g.nodes[e.b].radius);
        if (len < o.merge_ratio * r) {
          best = i, kind = 2, best_len = len;
        } else if (len < o.loop_ratio * r) {
          // A small cycle through two or more junctions (a tunnel of the hull): the part closing
          // it is dropped, which keeps everything connected.
          const float cycle = len + shortestPathAvoiding(g, e.a, e.b, i);
          if (cycle < o.loop_ratio * r) best = i, kind = 4, best_len = len;
        }
      }
    }
    if (best < 0) break;
    GEdge& e = g.edges[best];
    e.alive = false;
    if (kind == 1) {
      g.nodes[deg[e.a] == 1 ? e.a : e.b].alive = false;
      ++stats.pruned_spurs;
    } else if (kind == 2) {
      // b joins a: one node at the voxel-weighted mean, as thick as the thicker of the two.
      GNode& a = g.nodes[e.a];
      GNode& b = g.nodes[e.b];
      const float wa = float(a.voxel_count), wb = float(b.voxel_count);
      a.pos = (a.pos * wa + b.pos * wb) / (wa + wb);
      a.radius = std::max(a.radius, b.radius);
      a.voxel_count += b.voxel_count;
      b.alive = false;
      for (auto& other : g.edges) {
        if (!other.alive) continue;
        if (other.a == e.b) other.a = e.a;
        if (other.b == e.b) other.b = e.a;
      }
      ++stats.merged_junctions;
    } else {
      ++stats.dropped_loops;  // kind 3 (a junction's own loop) or 4 (a part closing a cycle)
    }
    g.joinAllDegreeTwo();
  }
}

// A human body has no loops: where the hull fuses a limb with the body (an arm hanging against
// the hip, thighs against the belly in a crouch) the cycle is cut where it is thinnest, i.e. the
// part with the smallest body radius along it among the parts that lie on a cycle. Returns
// false when the graph has no cycle left.
bool breakThinnestCycle(Graph& g, GraphStats& stats) {
  int best = -1;
  float best_r = std::numeric_limits<float>::infinity();
  for (int i = 0; i < int(g.edges.size()); ++i) {
    const GEdge& e = g.edges[i];
    if (!e.alive) continue;
    const float r = e.inner.empty() ? std::min(g.nodes[e.a].radius, g.nodes[e.b].radius)
                                    : e.min_radius;
    if (best >= 0 && r >= best_r) continue;
    const bool on_cycle = e.a == e.b || std::isfinite(shortestPathAvoiding(g, e.a, e.b, i));
    if (on_cycle) best = i, best_r = r;
  }
  if (best < 0) return false;
  g.edges[best].alive = false;
  ++stats.broken_loops;
  g.joinAllDegreeTwo();
  return true;
}

// See GraphOptions::max_ends. Prunes the shortest spur, other than the one ending highest (the
// head) and the two ending lowest (the feet), while the graph has more than max_ends ends; what
// a prune leaves is simplified again. Returns the spurs pruned.
int pruneExtraEnds(Graph& g, const GraphOptions& o, GraphStats& stats) {
  int pruned = 0;
  while (true) {
    const auto deg = g.degrees();
    std::vector<int> ends;
    for (int n = 0; n < int(g.nodes.size()); ++n)
      if (g.nodes[n].alive && deg[n] == 1) ends.push_back(n);
    if (int(ends.size()) <= o.max_ends) break;
    // Highest first, then lowest two; ties by index, so the order depends on the graph only.
    std::sort(ends.begin(), ends.end(), [&](int a, int b) {
      const float za = g.nodes[a].pos.z(), zb = g.nodes[b].pos.z();
      return za != zb ? za > zb : a < b;
    });
    std::vector<uint8_t> kept(g.nodes.size(), 0);
    kept[ends.front()] = 1;
    kept[ends[ends.size() - 1]] = kept[ends[ends.size() - 2]] = 1;
    int best = -1;
    float best_len = std::numeric_limits<float>::infinity();
    for (int i = 0; i < int(g.edges.size()); ++i) {
      const GEdge& e = g.edges[i];
      if (!e.alive || e.a == e.b || (deg[e.a] == 1) == (deg[e.b] == 1)) continue;
      const int tip = deg[e.a] == 1 ? e.a : e.b, junction = tip == e.a ? e.b : e.a;
      if (kept[tip] || deg[junction] < 3) continue;
      const float len = g.length(e);
      if (len < best_len) best = i, best_len = len;
    }
    if (best < 0) break;
    GEdge& e = g.edges[best];
    e.alive = false;
    g.nodes[deg[e.a] == 1 ? e.a : e.b].alive = false;
    ++pruned;
    simplify(g, o, stats);
  }
  return pruned;
}

std::vector<Eigen::Vector3f> smooth(std::vector<Eigen::Vector3f> pts, int passes) {
  for (int p = 0; p < passes && pts.size() > 2; ++p) {
    std::vector<Eigen::Vector3f> next = pts;
    for (size_t i = 1; i + 1 < pts.size(); ++i)
      next[i] = 0.25f * pts[i - 1] + 0.5f * pts[i] + 0.25f * pts[i + 1];
    pts.swap(next);
  }
  return pts;
}

// Douglas–Peucker over pts[a..b]: appends the indices strictly between a and b that the
// polyline within `tol` of pts needs, in order.
void keyPoints(const std::vector<Eigen::Vector3f>& pts, size_t a, size_t b, float tol,
               std::vector<size_t>& out) {
  if (b <= a + 1) return;
  const Eigen::Vector3f d = pts[b] - pts[a];
  const float len2 = d.squaredNorm();
  float worst = -1;
  size_t at = a;
  for (size_t i = a + 1; i < b; ++i) {
    const Eigen::Vector3f v = pts[i] - pts[a];
    const float t = len2 > 0 ? std::clamp(v.dot(d) / len2, 0.0f, 1.0f) : 0.0f;
    const float dist = (v - t * d).norm();
    if (dist > worst) worst = dist, at = i;
  }
  if (worst <= tol) return;
  keyPoints(pts, a, at, tol, out);
  out.push_back(at);
  keyPoints(pts, at, b, tol, out);
}

// Whether the straight path x -> y stays inside the volume, sampled every `step` metres from x
// (y included).
bool segmentInside(const RadiusField& field, const Eigen::Vector3f& x, const Eigen::Vector3f& y,
                   float step) {
  const float len = (y - x).norm();
  for (float t = 0; t <= len; t += step)
    if (field.at(x + (len > 0 ? t / len : 0.f) * (y - x)) <= 0) return false;
  return true;
}

// The body's radius at each of a part's points (`r`), and the indices of the part's straight
// pieces' ends (Douglas–Peucker within 0.35 times the median radius, at least 1.5 voxels; the
// first and the last point included).
std::vector<size_t> straightPieces(const std::vector<Eigen::Vector3f>& pts,
                                   const RadiusField& field, float voxel, std::vector<float>& r) {
  r.resize(pts.size());
  for (size_t i = 0; i < pts.size(); ++i) r[i] = field.at(pts[i]);
  const float tol = std::max(1.5f * voxel, 0.35f * median(r));
  std::vector<size_t> keys{0};
  keyPoints(pts, 0, pts.size() - 1, tol, keys);
  keys.push_back(pts.size() - 1);
  return keys;
}

// See GraphOptions::continue_limbs. `e` is a part from an endpoint to a junction; returns
// whether it was continued.
bool continueLimb(Graph& g, GEdge& e, bool tip_is_a, const RadiusField& field,
                  const GraphOptions& o, float voxel) {
  // The part from its tip to its junction.
  std::vector<Eigen::Vector3f> pts{g.nodes[tip_is_a ? e.a : e.b].pos};
  if (tip_is_a) {
    pts.insert(pts.end(), e.inner.begin(), e.inner.end());
  } else {
    pts.insert(pts.end(), e.inner.rbegin(), e.inner.rend());
  }
  const Eigen::Vector3f junction = g.nodes[tip_is_a ? e.b : e.a].pos;
  pts.push_back(junction);
  if (pts.size() < 8) return false;
  std::vector<float> r;
  const std::vector<size_t> keys = straightPieces(pts, field, voxel, r);
  // The limb's proximal axis: the last straight piece, before the one into the junction, that
  // is at least twice as long as the limb is thick there (shorter ones are the corner the
  // thinning rounded). Its end is where the thinning's curve left the limb.
  struct Piece {
    size_t from, to;
    float radius;  // the median over the piece's proximal half (limbs taper to their tips)
    bool long_enough;
  };
  std::vector<Piece> pieces;  // proximal first
  for (size_t k = keys.size() - 2; k >= 1; --k) {
    const size_t from = keys[k - 1], to = keys[k];
    const float rad = median(std::vector<float>(r.begin() + (from + to) / 2, r.begin() + to + 1));
    pieces.push_back(
        {from, to, rad, to >= from + 3 && rad > 0 && (pts[to] - pts[from]).norm() >= 2 * rad});
  }
  // Continues the part along piece [a, p] of a limb of radius r_limb; false (the part unchanged)
  // where a test fails.
  auto along = [&](size_t a, size_t p, float r_limb) -> bool {
    // The axis: the principal direction of the piece's points within four limb radii of its end
    // (a piece may run on, within the tolerance, round a slightly bent elbow), through their mean.
    while (a + 3 < p && (pts[p] - pts[a]).norm() > 4 * r_limb) ++a;
    Eigen::Vector3f mean(0, 0, 0);
    for (size_t i = a; i <= p; ++i) mean += pts[i];
    mean /= float(p - a + 1);
    Eigen::Matrix3f cov = Eigen::Matrix3f::Zero();
    for (size_t i = a; i <= p; ++i) cov += (pts[i] - mean) * (pts[i] - mean).transpose();
    Eigen::Vector3f u = pts[p] - pts[a];
    for (int it = 0; it < 20; ++it) u = (cov * u).normalized();  // power iteration
    if ((pts[p] - pts[a]).dot(u) < 0) u = -u;
    const Eigen::Vector3f start = mean + (pts[p] - mean).dot(u) * u;
    const Eigen::Vector3f to_j = junction - start;
    const float offset = (to_j - to_j.dot(u) * u).norm();
    if (offset < o.continue_offset_ratio * r_limb) return false;  // the limb points at its junction
    // Along the axis to where the line leaves the volume.
    const float step = 0.5f * voxel;
    const float max_len = float(o.continue_exit_ratio) * r_limb;
    float exit_t = 0, deepest = 0;
    bool exits = false;
    for (float t = 0; t <= max_len; t += step) {
      const float rad = field.at(start + t * u);
      if (rad <= 0) {
        exits = true;
        exit_t = t;
        break;
      }
      deepest = std::max(deepest, rad);
    }
    // Along a fused limb its own outer surface goes on, so the line stays about the limb's radius
    // from the outside until it leaves; a line that gets much deeper runs into the body.
    if (!exits || deepest > o.continue_depth_ratio * r_limb) return false;
    // The limb's end lies under the surface where its line leaves: a capsule's axis ends one
    // radius inside its cap, and the top of a shoulder is the deltoid over the joint.
    const float reach = exit_t - float(o.continue_cap_ratio) * r_limb;
    if (reach < voxel) return false;
    const Eigen::Vector3f end = start + reach * u;
    // The join from the limb's end to the junction must stay inside, and the end must lie
    // outside the junction's own ball (see GraphOptions::continue_min_join_ratio).
    const float join = (junction - end).norm();
    if (join < float(o.continue_min_join_ratio) * field.at(junction)) return false;
    if (!segmentInside(field, end, junction, step)) return false;
    std::vector<Eigen::Vector3f> inner(pts.begin() + 1, pts.begin() + p + 1);
    for (float t = voxel; t < reach; t += voxel) inner.push_back(start + t * u);
    inner.push_back(end);
    for (float t = voxel; t < join; t += voxel) inner.push_back(end + (t / join) * (junction - end));
    if (!tip_is_a) std::reverse(inner.begin(), inner.end());
    e.inner = std::move(inner);
    for (const auto& q : e.inner) e.min_radius = std::min(e.min_radius, field.at(q));
    return true;
  };
  for (size_t q = 0; q < pieces.size(); ++q) {
    if (!pieces[q].long_enough) continue;
    if (along(pieces[q].from, pieces[q].to, pieces[q].radius)) return true;
    // A more proximal piece, too short for the fused body's thickness beside it but long for
    // the limb's (see GraphOptions::continue_retry_proximal).
    if (o.continue_retry_proximal)
      for (size_t w = 0; w < q; ++w) {
        const Piece& c = pieces[w];
        if (c.to >= c.from + 3 && c.radius > 0 &&
            (pts[c.to] - pts[c.from]).norm() >= 2 * pieces[q].radius &&
            along(c.from, c.to, c.radius))
          return true;
      }
    return false;
  }
  return false;
}

// See GraphOptions::sharpen_corners. Returns the corners sharpened.
int sharpenCorners(Graph& g, const RadiusField& field, const GraphOptions& o, float voxel) {
  const auto deg = g.degrees();
  const float min_cos = float(std::cos(o.corner_min_turn_deg * M_PI / 180.0));
  const float span = float(o.corner_span_ratio), gap = float(o.corner_gap_ratio);
  const float step = 0.5f * voxel;
  const auto inside = [&](const Eigen::Vector3f& x, const Eigen::Vector3f& y) {
    return segmentInside(field, x, y, step);
  };
  int sharpened = 0;
  for (auto& e : g.edges) {
    if (!e.alive || e.a == e.b) continue;
    std::vector<Eigen::Vector3f> pts{g.nodes[e.a].pos};
    pts.insert(pts.end(), e.inner.begin(), e.inner.end());
    pts.push_back(g.nodes[e.b].pos);
    if (pts.size() < 8) continue;
    std::vector<float> r;
    const std::vector<size_t> keys = straightPieces(pts, field, voxel, r);
    const bool a_tip = deg[e.a] == 1, b_tip = deg[e.b] == 1;
    std::vector<Eigen::Vector3f> out{pts[0]};
    const auto copy = [&](size_t from, size_t to) {  // pts (from, to]
      for (size_t i = from + 1; i <= to; ++i) out.push_back(pts[i]);
    };
    const auto line = [&](const Eigen::Vector3f& x, const Eigen::Vector3f& y) {  // (x, y]
      const float len = (y - x).norm();
      for (float t = voxel; t < len; t += voxel) out.push_back(x + (t / len) * (y - x));
      out.push_back(y);
    };
    // Piece q is [keys[q], keys[q + 1]]; long: at least twice as long as the body is thick
    // along it.
    const size_t n = keys.size() - 1;
    std::vector<float> radius(n);
    std::vector<uint8_t> is_long(n);
    for (size_t q = 0; q < n; ++q) {
      radius[q] = median(std::vector<float>(r.begin() + keys[q], r.begin() + keys[q + 1] + 1));
      is_long[q] = radius[q] > 0 && (pts[keys[q + 1]] - pts[keys[q]]).norm() >= 2 * radius[q];
    }
    bool changed = false;
    size_t q = 0;
    while (q < n) {
      // Long pieces q and w > q + 1; what lies between them is the rounded stretch (the first
      // long piece after q + 1, or q + 2).
      size_t w = q + 2;
      while (w < n && !is_long[w]) ++w;
      const bool at_tip = (a_tip && q == 0) || (b_tip && w == n - 1);
      if (is_long[q] && w < n && !at_tip) {
        const size_t k0 = keys[q], k1 = keys[q + 1], k2 = keys[w], k3 = keys[w + 1];
        const float rad = std::max(radius[q], radius[w]);
        const Eigen::Vector3f u1 = (pts[k1] - pts[k0]).normalized();
        const Eigen::Vector3f u3 = (pts[k3] - pts[k2]).normalized();
        const float c = u1.dot(u3), den = 1 - c * c;
        float stretch = 0;
        for (size_t i = k1; i < k2; ++i) stretch += (pts[i + 1] - pts[i]).norm();
        if (c <= min_cos && den > 1e-4f && stretch <= span * rad) {
          // The closest points of the lines k1 + s u1 and k2 + t u3: the first goes on past
          // k1 (s > 0), the second comes from before k2 (t < 0).
          const Eigen::Vector3f d = pts[k1] - pts[k2];
          const float s = (c * u3.dot(d) - u1.dot(d)) / den;
          const float t = (u3.dot(d) - c * u1.dot(d)) / den;
          const Eigen::Vector3f p1 = pts[k1] + s * u1, p3 = pts[k2] + t * u3;
          const Eigen::Vector3f corner = 0.5f * (p1 + p3);
          if (s > 0 && t < 0 && s <= span * rad && -t <= span * rad &&
              (p1 - p3).norm() <= gap * rad && inside(pts[k1], corner) &&
              inside(corner, pts[k2])) {
            copy(k0, k1);
            line(pts[k1], corner);
            line(corner, pts[k2]);
            changed = true;
            q = w;
            continue;
          }
        }
      }
      copy(keys[q], keys[q + 1]);
      ++q;
    }
    if (!changed) continue;
    e.inner.assign(out.begin() + 1, out.end() - 1);
    for (const auto& q : e.inner) e.min_radius = std::min(e.min_radius, field.at(q));
    ++sharpened;
  }
  return sharpened;
}

void continueLimbs(Graph& g, const RadiusField& field, const GraphOptions& o, float voxel,
                   GraphStats& stats) {
  const auto deg = g.degrees();
  for (auto& e : g.edges) {
    if (!e.alive || e.a == e.b) continue;
    const bool a_tip = deg[e.a] == 1, b_tip = deg[e.b] == 1;
    if (a_tip == b_tip || deg[a_tip ? e.b : e.a] < 3) continue;
    stats.continued_limbs += continueLimb(g, e, a_tip, field, o, voxel);
  }
}

}  // namespace

void orientParts(Skeleton& s) {
  Eigen::Vector3d sum(0, 0, 0);
  size_t count = 0;
  for (const auto& part : s.parts)
    for (const auto& p : part.points) {
      sum += p.cast<double>();
      ++count;
    }
  if (count == 0) return;
  const Eigen::Vector3f g = (sum / double(count)).cast<float>();
  for (auto& part : s.parts) {
    if (part.start_node == part.end_node || part.points.empty()) continue;
    if ((part.points.back() - g).norm() < (part.points.front() - g).norm()) {
      std::reverse(part.points.begin(), part.points.end());
      std::swap(part.start_node, part.end_node);
    }
  }
}

int skeletonComponents(const Skeleton& s) {
  std::vector<int> p(s.nodes.size());
  std::iota(p.begin(), p.end(), 0);
  for (const auto& part : s.parts) p[findRoot(p, part.start_node)] = findRoot(p, part.end_node);
  int c = 0;
  for (int i = 0; i < int(p.size()); ++i) c += findRoot(p, i) == i;
  return c;
}

int skeletonLoops(const Skeleton& s) {
  return int(s.parts.size()) - int(s.nodes.size()) + skeletonComponents(s);
}

Skeleton buildSkeleton(const ThinResult& thinned, const GraphOptions& options, GraphStats* out) {
  GraphStats stats;
  Graph g = traceVoxels(thinned, stats);
  // Spurs are pruned before cycles are cut (what a cut leaves is pruned after it): measured on
  // studio hulls, cutting first keeps more bumps that later look like limbs. The price: a hand
  // that hangs less than a spur's length below a bridge to the hip is pruned with the spur.
  const RadiusField field(thinned);
  simplify(g, options, stats);
  if (options.break_loops)
    while (breakThinnestCycle(g, stats)) simplify(g, options, stats);
  if (options.max_ends > 0) stats.pruned_extra_ends = pruneExtraEnds(g, options, stats);
  if (options.continue_limbs)
    continueLimbs(g, field, options, float(thinned.skeleton.voxel_size), stats);
  if (options.sharpen_corners)
    stats.sharpened_corners =
        sharpenCorners(g, field, options, float(thinned.skeleton.voxel_size));
  const auto deg = g.degrees();
  Skeleton s;
  std::vector<int> new_index(g.nodes.size(), -1);
  for (int i = 0; i < int(g.nodes.size()); ++i) {
    if (!g.nodes[i].alive) continue;
    new_index[i] = int(s.nodes.size());
    SkeletonNode node;
    node.position = g.nodes[i].pos;
    node.kind = deg[i] == 0   ? SkeletonNode::Kind::kIsolated
                : deg[i] == 1 ? SkeletonNode::Kind::kEndpoint
                              : SkeletonNode::Kind::kJunction;
    s.nodes.push_back(node);
  }
  for (const auto& e : g.edges) {
    if (!e.alive) continue;
    SkeletonPart part;
    part.start_node = new_index[e.a];
    part.end_node = new_index[e.b];
    part.points.reserve(e.inner.size() + 2);
    part.points.push_back(g.nodes[e.a].pos);
    part.points.insert(part.points.end(), e.inner.begin(), e.inner.end());
    part.points.push_back(g.nodes[e.b].pos);
    part.points = smooth(std::move(part.points), options.smoothing_passes);
    s.parts.push_back(std::move(part));
  }
  orientParts(s);
  stats.components = skeletonComponents(s);
  stats.loops = skeletonLoops(s);
  s.valid = !s.nodes.empty();
  stats.fused = s.valid && stats.components == 1 && stats.loops == 0 &&
                s.endpointCount() < options.fused_below_ends;
  if (out) *out = stats;
  return s;
}

}  // namespace mugen::skeleton
