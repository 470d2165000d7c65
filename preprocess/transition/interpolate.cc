#include "preprocess/transition/interpolate.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <tbb/parallel_for.h>

#include "core/error.h"

namespace mugen::transition {

namespace {

using Vec3 = Eigen::Vector3f;

// Unit vectors a -> b turned through the fraction t of the angle between them.
Vec3 slerpDirection(const Vec3& a, const Vec3& b, double t) {
  const double c = std::clamp(static_cast<double>(a.dot(b)), -1.0, 1.0);
  const double theta = std::acos(c);
  if (theta < 1e-6) return ((1 - t) * a + t * b).normalized();
  if (M_PI - theta < 1e-4) {
    // Opposite directions: any perpendicular axis turns one into the other.
    const Vec3 axis = a.unitOrthogonal();
    return Eigen::AngleAxisf(static_cast<float>(theta * t), axis) * a;
  }
  const double s = std::sin(theta);
  return (static_cast<float>(std::sin((1 - t) * theta) / s) * a +
          static_cast<float>(std::sin(t * theta) / s) * b)
      .normalized();
}

// Parts in the order their start points lie from the source skeleton's centroid, so that a part
// starting at a junction is placed after the part that ends there.
std::vector<size_t> partOrder(const PartPairs& pairs) {
  Vec3 centroid = Vec3::Zero();
  size_t n = 0;
  for (const auto& part : pairs.source)
    for (const auto& p : part) {
      centroid += p;
      ++n;
    }
  if (n) centroid /= static_cast<float>(n);
  std::vector<size_t> order(pairs.source.size());
  for (size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    const float da = pairs.source[a].empty() ? 0 : (pairs.source[a].front() - centroid).norm();
    const float db = pairs.source[b].empty() ? 0 : (pairs.source[b].front() - centroid).norm();
    return da < db;
  });
  return order;
}

void checkPairs(const PartPairs& pairs) {
  MUGEN_CHECK(pairs.source.size() == pairs.target.size(), "transition",
              "source has " << pairs.source.size() << " parts, target " << pairs.target.size());
  for (size_t k = 0; k < pairs.source.size(); ++k)
    MUGEN_CHECK(pairs.source[k].size() == pairs.target[k].size() && !pairs.source[k].empty(),
                "transition", "part " << k << " has " << pairs.source[k].size() << " source and "
                                      << pairs.target[k].size() << " target points");
}

int nodeAt(const std::vector<int>& v, size_t k) { return k < v.size() ? v[k] : -1; }

}  // namespace

std::vector<std::vector<Vec3>> interpolateSkeleton(const PartPairs& pairs, double t) {
  checkPairs(pairs);
  std::vector<std::vector<Vec3>> out(pairs.source.size());
  std::map<int, Vec3> node_pos;  // interpolated junction positions already placed
  // Parts are placed outward from the centre: next is a part whose start node is already placed
  // (so it stays joined there), else the part starting nearest the centroid.
  const std::vector<size_t> by_distance = partOrder(pairs);
  std::vector<bool> done(pairs.source.size(), false);
  for (size_t placed = 0; placed < pairs.source.size(); ++placed) {
    size_t k = pairs.source.size();
    for (size_t c : by_distance) {
      if (done[c]) continue;
      const int start = nodeAt(pairs.source_start_node, c);
      if (start >= 0 && node_pos.count(start)) {
        k = c;
        break;
      }
      if (k == pairs.source.size()) k = c;
    }
    done[k] = true;
    const auto& ps = pairs.source[k];
    const auto& pt = pairs.target[k];
    auto& q = out[k];
    q.resize(ps.size());
    const int start = nodeAt(pairs.source_start_node, k), end = nodeAt(pairs.source_end_node, k);
    const auto it = start >= 0 ? node_pos.find(start) : node_pos.end();
    q[0] = it != node_pos.end() ? it->second
                                : Vec3((1 - t) * ps[0] + t * pt[0]);
    for (size_t p = 1; p < ps.size(); ++p) {
      // Eq. 7-10: the predecessor plus the blend of the two segment vectors; the blend turns the
      // direction and blends the length so that the segment keeps its length.
      const Vec3 d1 = ps[p] - ps[p - 1], d2 = pt[p] - pt[p - 1];
      const float l1 = d1.norm(), l2 = d2.norm();
      Vec3 d;
      if (l1 < 1e-9f || l2 < 1e-9f) {
        d = (1 - t) * d1 + t * d2;
      } else {
        const float len = static_cast<float>((1 - t) * l1 + t * l2);
        d = len * slerpDirection(d1 / l1, d2 / l2, t);
      }
      q[p] = q[p - 1] + d;
    }
    if (start >= 0 && !node_pos.count(start)) node_pos[start] = q.front();
    if (end >= 0) {
      const auto placed_end = node_pos.find(end);
      if (placed_end == node_pos.end()) {
        node_pos[end] = q.back();
      } else if (q.size() > 1) {
        // The part closes onto a node another part already placed (a loop, or a part running
        // toward the centre): spread the gap along it so that the skeleton stays joined.
        const Vec3 gap = placed_end->second - q.back();
        for (size_t p = 1; p < q.size(); ++p)
          q[p] += gap * (static_cast<float>(p) / static_cast<float>(q.size() - 1));
      }
    }
  }
  return out;
}

std::vector<std::vector<Vec3>> interpolateSkeletonLinear(const PartPairs& pairs, double t) {
  checkPairs(pairs);
  std::vector<std::vector<Vec3>> out(pairs.source.size());
  for (size_t k = 0; k < pairs.source.size(); ++k)
    for (size_t p = 0; p < pairs.source[k].size(); ++p)
      out[k].push_back((1 - t) * pairs.source[k][p] + t * pairs.target[k][p]);
  return out;
}

Skeleton skeletonFromParts(const std::vector<std::vector<Vec3>>& parts, const PartPairs& pairs) {
  Skeleton s;
  std::map<int, int> node_index;  // source node id -> index in s.nodes
  std::map<int, int> degree;
  auto node = [&](int id, const Vec3& pos) {
    if (id < 0) {  // no id: a node of its own
      s.nodes.push_back({pos, SkeletonNode::Kind::kEndpoint});
      return static_cast<int>(s.nodes.size() - 1);
    }
    ++degree[id];
    auto it = node_index.find(id);
    if (it != node_index.end()) return it->second;
    s.nodes.push_back({pos, SkeletonNode::Kind::kEndpoint});
    node_index[id] = static_cast<int>(s.nodes.size() - 1);
    return node_index[id];
  };
  for (size_t k = 0; k < parts.size(); ++k) {
    SkeletonPart part;
    part.points = parts[k];
    part.start_node = node(nodeAt(pairs.source_start_node, k), parts[k].front());
    part.end_node = node(nodeAt(pairs.source_end_node, k), parts[k].back());
    // Keep the polyline's ends exactly at the node positions shared with other parts.
    part.points.front() = s.nodes[part.start_node].position;
    part.points.back() = s.nodes[part.end_node].position;
    s.parts.push_back(std::move(part));
  }
  for (auto& [id, idx] : node_index)
    s.nodes[idx].kind = degree[id] >= 2 ? SkeletonNode::Kind::kJunction : SkeletonNode::Kind::kEndpoint;
  return s;
}

namespace {

// Flat list of skeleton points (part, index) and their positions.
struct PointSet {
  std::vector<Vec3> pos;
  std::vector<std::pair<int, int>> ref;
};

PointSet flatten(const std::vector<std::vector<Vec3>>& parts) {
  PointSet s;
  for (size_t k = 0; k < parts.size(); ++k)
    for (size_t p = 0; p < parts[k].size(); ++p) {
      s.pos.push_back(parts[k][p]);
      s.ref.push_back({static_cast<int>(k), static_cast<int>(p)});
    }
  return s;
}

// Eq. 11-12: the nearest skeleton point that the vertex faces (its normal points away from the
// skeleton point), or the nearest one when it faces none.
std::vector<int> followPoints(const Mesh& m, const PointSet& pts, size_t* unfacing) {
  std::vector<int> follow(m.positions.size(), 0);
  std::vector<uint8_t> fell_back(m.positions.size(), 0);
  tbb::parallel_for(size_t{0}, m.positions.size(), [&](size_t i) {
    const Vec3& v = m.positions[i];
    const Vec3& n = m.normals[i];
    float best = std::numeric_limits<float>::max(), best_any = best;
    int bi = -1, bi_any = 0;
    for (size_t j = 0; j < pts.pos.size(); ++j) {
      const Vec3 d = v - pts.pos[j];
      const float d2 = d.squaredNorm();
      if (d2 < best_any) {
        best_any = d2;
        bi_any = static_cast<int>(j);
      }
      if (d2 < best && n.dot(d) > 0) {
        best = d2;
        bi = static_cast<int>(j);
      }
    }
    follow[i] = bi >= 0 ? bi : bi_any;
    fell_back[i] = bi < 0;
  });
  if (unfacing)
    for (uint8_t f : fell_back) *unfacing += f;
  return follow;
}

// Local frames (Eq. 14-16, 19-20) of every skeleton point at every step j = 0 .. f+1 of the
// interpolation: x along the segment, y along the point's motion toward the next step
// (orthogonalised), z = x × y. A point that hardly moves has no motion direction; it uses the
// world's up (or x) made orthogonal to the segment instead, at every step, so its frames stay
// consistent along the path.
struct Frames {
  // rot[j][point] columns x y z; origin[j][point].
  std::vector<std::vector<Eigen::Matrix3f>> rot;
  std::vector<std::vector<Vec3>> origin;
};

Frames buildFrames(const std::vector<std::vector<std::vector<Vec3>>>& steps) {
  const size_t nsteps = steps.size();
  Frames F;
  F.rot.resize(nsteps);
  F.origin.resize(nsteps);
  std::vector<PointSet> flat;
  for (const auto& s : steps) flat.push_back(flatten(s));
  const size_t npts = flat[0].pos.size();
  auto segment = [&](size_t j, size_t i) {
    const auto [k, p] = flat[j].ref[i];
    const auto& part = steps[j][k];
    Vec3 d = part.size() < 2 ? Vec3(0, 0, 1)
             : p > 0         ? Vec3(part[p] - part[p - 1])
                             : Vec3(part[1] - part[0]);
    const float n = d.norm();
    return n > 1e-9f ? Vec3(d / n) : Vec3(0, 0, 1);
  };
  auto motion = [&](size_t j, size_t i) {
    const size_t a = j + 1 < nsteps ? j : j - 1;  // the last step reuses the one before
    return Vec3(flat[a + 1].pos[i] - flat[a].pos[i]);
  };
  std::vector<uint8_t> use_motion(npts, 1);
  for (size_t i = 0; i < npts; ++i)
    for (size_t j = 0; j < nsteps; ++j) {
      const Vec3 x = segment(j, i);
      const Vec3 m = motion(j, i);
      if ((m - m.dot(x) * x).norm() < 2e-4f) {
        use_motion[i] = 0;
        break;
      }
    }
  for (size_t j = 0; j < nsteps; ++j) {
    F.rot[j].resize(npts);
    F.origin[j] = flat[j].pos;
    for (size_t i = 0; i < npts; ++i) {
      const Vec3 x = segment(j, i);
      Vec3 ref = use_motion[i] ? motion(j, i) : Vec3(0, 0, 1);
      if (!use_motion[i] && std::abs(x.z()) > 0.95f) ref = Vec3(1, 0, 0);
      Vec3 y = ref - ref.dot(x) * x;
      y = y.norm() > 1e-12f ? Vec3(y.normalized()) : Vec3(x.unitOrthogonal());
      F.rot[j][i].col(0) = x;
      F.rot[j][i].col(1) = y;
      F.rot[j][i].col(2) = x.cross(y);
    }
  }
  return F;
}

// Vertex-to-vertex adjacency of a mesh.
std::vector<std::vector<uint32_t>> adjacency(const Mesh& m) {
  std::vector<std::vector<uint32_t>> adj(m.positions.size());
  for (const Triangle& t : m.triangles)
    for (int e = 0; e < 3; ++e) {
      adj[t[e]].push_back(t[(e + 1) % 3]);
      adj[t[(e + 1) % 3]].push_back(t[e]);
    }
  for (auto& a : adj) {
    std::sort(a.begin(), a.end());
    a.erase(std::unique(a.begin(), a.end()), a.end());
  }
  return adj;
}

}  // namespace

TransitionFrames interpolateTransition(const Mesh& source_in, const Mesh& target_in,
                                       const PartPairs& pairs, const TransitionOptions& options) {
  checkPairs(pairs);
  MUGEN_CHECK(options.frames >= 1, "transition", "needs at least one in-between frame");
  if (source_in.empty() || target_in.empty()) {
    // Skeleton-only clips (no surface): the transition carries the skeletons alone.
    TransitionFrames out;
    for (int k = 1; k <= options.frames; ++k) {
      const double t = static_cast<double>(k) / (options.frames + 1);
      out.t.push_back(t);
      out.meshes.emplace_back();
      out.skeletons.push_back(skeletonFromParts(interpolateSkeleton(pairs, t), pairs));
    }
    return out;
  }
  Mesh source = source_in, target = target_in;
  if (source.normals.size() != source.positions.size()) source.computeNormals();
  if (target.normals.size() != target.positions.size()) target.computeNormals();

  // The skeleton at every step j: j = 0 the source, j = f + 1 the target.
  const int f = options.frames;
  const int nsteps = f + 2;
  std::vector<std::vector<std::vector<Vec3>>> steps(nsteps);
  std::vector<double> ts(nsteps);
  for (int j = 0; j < nsteps; ++j) {
    ts[j] = static_cast<double>(j) / (f + 1);
    steps[j] = interpolateSkeleton(pairs, ts[j]);
  }
  const Frames frames = buildFrames(steps);
  const PointSet src_pts = flatten(steps.front());
  const PointSet tgt_pts = flatten(steps.back());

  TransitionFrames out;
  const std::vector<int> follow_src = followPoints(source, src_pts, &out.unfacing_vertices);
  const std::vector<int> follow_tgt = followPoints(target, tgt_pts, nullptr);

  // Target vertices grouped by the point they follow, in that point's local frame at the end.
  const size_t npts = src_pts.pos.size();
  std::vector<std::vector<uint32_t>> groups(npts);
  for (size_t i = 0; i < target.positions.size(); ++i) groups[follow_tgt[i]].push_back(static_cast<uint32_t>(i));
  const int last = nsteps - 1;
  auto toLocal = [&](int j, int point, const Vec3& v) {
    return Vec3(frames.rot[j][point].transpose() * (v - frames.origin[j][point]));
  };
  auto toWorld = [&](int j, int point, const Vec3& l) {
    return Vec3(frames.origin[j][point] + frames.rot[j][point] * l);
  };
  std::vector<Vec3> tgt_local(target.positions.size());
  for (size_t i = 0; i < target.positions.size(); ++i) tgt_local[i] = toLocal(last, follow_tgt[i], target.positions[i]);

  // Each source vertex's corresponding target vertex: the nearest in the local frame of the
  // same skeleton point; where no target vertex follows that point, the nearest of the
  // neighbouring points of the same part, and failing that the nearest in the world.
  std::vector<uint32_t> match(source.positions.size());
  tbb::parallel_for(size_t{0}, source.positions.size(), [&](size_t i) {
    const int g = follow_src[i];
    const Vec3 l = toLocal(0, g, source.positions[i]);
    const auto [part, idx] = src_pts.ref[g];
    float best = std::numeric_limits<float>::max();
    int64_t bi = -1;
    for (int r = 0; r < 4 && bi < 0; ++r) {
      for (int sgn : {-1, 1}) {
        if (r == 0 && sgn > 0) continue;
        const int p = idx + sgn * r;
        const int gi = g + (p - idx);
        if (p < 0 || gi < 0 || static_cast<size_t>(gi) >= npts || src_pts.ref[gi].first != part) continue;
        for (uint32_t v : groups[gi]) {
          const Vec3 lv = r == 0 ? tgt_local[v] : toLocal(last, g, target.positions[v]);
          const float d = (lv - l).squaredNorm();
          if (d < best) {
            best = d;
            bi = v;
          }
        }
      }
    }
    if (bi < 0)
      for (size_t v = 0; v < target.positions.size(); ++v) {
        const float d = (target.positions[v] - source.positions[i]).squaredNorm();
        if (d < best) {
          best = d;
          bi = static_cast<int64_t>(v);
        }
      }
    match[i] = static_cast<uint32_t>(bi);
  });

  // Local positions at both ends (Eq. 13), in the frames of the point the source vertex follows.
  std::vector<Vec3> l1(source.positions.size()), l2(source.positions.size());
  for (size_t i = 0; i < l1.size(); ++i) {
    l1[i] = toLocal(0, follow_src[i], source.positions[i]);
    l2[i] = toLocal(last, follow_src[i], target.positions[match[i]]);
  }
  // Smooth the correspondence field (the local displacement l2 - l1) over the source surface,
  // so that neighbouring vertices that found neighbouring but not adjacent partners do not tear
  // the surface apart. Local displacements are small where the shapes agree, so smoothing them
  // does not shrink the shape (smoothing world displacements of a bending limb would).
  std::vector<Vec3> disp(l1.size()), tmp(l1.size());
  for (size_t i = 0; i < disp.size(); ++i) disp[i] = l2[i] - l1[i];
  const auto adj = adjacency(source);
  for (int it = 0; it < options.smoothing_iterations; ++it) {
    tbb::parallel_for(size_t{0}, disp.size(), [&](size_t i) {
      if (adj[i].empty()) {
        tmp[i] = disp[i];
        return;
      }
      Vec3 s = Vec3::Zero();
      for (uint32_t j : adj[i]) s += disp[j];
      tmp[i] = 0.5f * disp[i] + 0.5f * s / static_cast<float>(adj[i].size());
    });
    disp.swap(tmp);
  }
  for (size_t i = 0; i < l2.size(); ++i) l2[i] = l1[i] + disp[i];

  for (int k = 1; k <= f; ++k) {
    const double t = ts[k];
    Mesh m;
    m.triangles = source.triangles;
    m.positions.resize(source.positions.size());
    m.colors.resize(source.positions.size());
    const bool colours = source.colors.size() == source.positions.size() &&
                         target.colors.size() == target.positions.size();
    for (size_t i = 0; i < m.positions.size(); ++i) {
      // Eq. 17-18: blend locally, back to the world through the interpolated frame.
      const Vec3 l = static_cast<float>(1 - t) * l1[i] + static_cast<float>(t) * l2[i];
      m.positions[i] = toWorld(k, follow_src[i], l);
      if (colours) {
        const Rgb& a = source.colors[i];
        const Rgb& b = target.colors[match[i]];
        for (int c = 0; c < 3; ++c)
          m.colors[i][c] = static_cast<uint8_t>(std::lround((1 - t) * a[c] + t * b[c]));
      } else {
        m.colors[i] = {200, 200, 200};
      }
    }
    m.computeNormals();
    out.t.push_back(t);
    out.meshes.push_back(std::move(m));
    out.skeletons.push_back(skeletonFromParts(steps[k], pairs));
  }
  return out;
}

}  // namespace mugen::transition
