#include "preprocess/transition/interpolate.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "core/error.h"
#include "preprocess/transition/morph.h"
#include "preprocess/transition/refine.h"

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

// Eq. 8 with the direction turned and the length blended, so that the length is kept.
Vec3 blendSegment(const Vec3& d1, const Vec3& d2, double t) {
  const float l1 = d1.norm(), l2 = d2.norm();
  if (l1 < 1e-9f || l2 < 1e-9f) return (1 - t) * d1 + t * d2;
  const float len = static_cast<float>((1 - t) * l1 + t * l2);
  return len * slerpDirection(d1 / l1, d2 / l2, t);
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
      q[p] = q[p - 1] + blendSegment(ps[p] - ps[p - 1], pt[p] - pt[p - 1], t);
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
  // A node shared by several parts sits at the mean of their ends there (they differ where the
  // interpolated parts do not quite meet), so that no part is bent toward one neighbour's end.
  std::map<int, Vec3> end_sum;
  for (size_t k = 0; k < parts.size(); ++k) {
    const int a = nodeAt(pairs.source_start_node, k), b = nodeAt(pairs.source_end_node, k);
    for (const auto& [id, end] : {std::pair{a, parts[k].front()}, std::pair{b, parts[k].back()}}) {
      if (id < 0) continue;
      end_sum.try_emplace(id, Vec3::Zero()).first->second += end;
      ++degree[id];
    }
  }
  auto node = [&](int id, const Vec3& pos) {
    if (id < 0) {  // no id: a node of its own
      s.nodes.push_back({pos, SkeletonNode::Kind::kEndpoint});
      return static_cast<int>(s.nodes.size() - 1);
    }
    auto it = node_index.find(id);
    if (it != node_index.end()) return it->second;
    s.nodes.push_back({Vec3(end_sum[id] / static_cast<float>(degree[id])), SkeletonNode::Kind::kEndpoint});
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

// Eq. 7-10 for each part on its own: exact at both ends, which the junction-keeping version is
// not where the two skeletons' topologies disagree. A part joined to others at either end is
// built from both ends (a chain from the blend of its start points, one from the blend of its end
// points, blended along the part), so that neither end swings away: rooted at its free start
// alone, an arm thinned from the hand to the shoulder and straightened by 85 degrees pushed its
// shoulder end into the trunk, which lost 10 % of its volume half way (rooted at the junction
// end alone, the suite's worst edge step was 3.3x against 2.1x). A part on its own is rooted at
// its start. The mesh rides this one.
std::vector<std::vector<Vec3>> interpolatePartsFree(const PartPairs& pairs, double t) {
  std::map<int, int> degree;
  for (size_t k = 0; k < pairs.source.size(); ++k) {
    if (k < pairs.source_start_node.size() && pairs.source_start_node[k] >= 0) ++degree[pairs.source_start_node[k]];
    if (k < pairs.source_end_node.size() && pairs.source_end_node[k] >= 0) ++degree[pairs.source_end_node[k]];
  }
  auto junction = [&](const std::vector<int>& nodes, size_t k) {
    return k < nodes.size() && nodes[k] >= 0 && degree[nodes[k]] >= 2;
  };
  std::vector<std::vector<Vec3>> out(pairs.source.size());
  for (size_t k = 0; k < pairs.source.size(); ++k) {
    const auto& ps = pairs.source[k];
    const auto& pt = pairs.target[k];
    auto& q = out[k];
    const size_t n = ps.size();
    q.resize(n);
    if (n == 0) continue;
    const bool at_start = junction(pairs.source_start_node, k), at_end = junction(pairs.source_end_node, k);
    std::vector<Vec3> from_start(n), from_end(n);
    from_start[0] = (1 - t) * ps[0] + t * pt[0];
    for (size_t p = 1; p < n; ++p)
      from_start[p] = from_start[p - 1] + blendSegment(ps[p] - ps[p - 1], pt[p] - pt[p - 1], t);
    from_end[n - 1] = (1 - t) * ps[n - 1] + t * pt[n - 1];
    for (size_t p = n - 1; p-- > 0;) from_end[p] = from_end[p + 1] + blendSegment(ps[p] - ps[p + 1], pt[p] - pt[p + 1], t);
    for (size_t p = 0; p < n; ++p) {
      // A part joined to others is held at both ends (the chains blended along the part); a
      // part on its own is rooted at its start.
      const float w = (at_start || at_end) && n > 1 ? static_cast<float>(p) / static_cast<float>(n - 1) : 0.0f;
      q[p] = (1 - w) * from_start[p] + w * from_end[p];
    }
  }
  return out;
}

}  // namespace

size_t orientTargetParts(PartPairs* pairs) {
  MUGEN_CHECK(pairs->source.size() == pairs->target.size(), "transition",
              pairs->source.size() << " source parts, " << pairs->target.size() << " target parts");
  size_t turned = 0;
  for (size_t k = 0; k < pairs->source.size(); ++k) {
    const auto& s = pairs->source[k];
    auto& t = pairs->target[k];
    if (s.size() != t.size() || s.size() < 2) continue;
    double forward = 0, backward = 0;
    for (size_t p = 0; p < s.size(); ++p) {
      forward += (s[p] - t[p]).norm();
      backward += (s[p] - t[t.size() - 1 - p]).norm();
    }
    if (backward < forward) {
      std::reverse(t.begin(), t.end());
      ++turned;
    }
  }
  return turned;
}

double easedBlend(double t, double ease) {
  const double s = t * t * (3 - 2 * t);
  return (1 - ease) * t + ease * s;
}

SwitchPlan planSwitch(const Mesh& source, const Mesh& target, const std::vector<std::vector<Vec3>>& from_source,
                      const std::vector<std::vector<Vec3>>& from_target, bool refine) {
  const int f = static_cast<int>(from_source.size()) - 1;
  MUGEN_CHECK(f >= 1 && static_cast<int>(from_target.size()) == f + 1, "transition switch",
              "positions for " << from_source.size() << " and " << from_target.size() << " frames");
  SwitchPlan best;
  best.first_target = f == 1 ? 2 : (f + 1) / 2 + 1;  // the middle (frame 1 alone: all the source's)
  best.splits.assign(f + 1, 0);
  if (f == 1) return best;
  std::vector<double> edge_source(f + 1), edge_target(f + 1);
  for (int k = 1; k <= f; ++k) {
    edge_source[k] = meanEdgeLength(source.triangles, from_source[k]);
    edge_target[k] = meanEdgeLength(target.triangles, from_target[k]);
  }
  const double edge_first = meanEdgeLength(source.triangles, source.positions);
  const double edge_last = meanEdgeLength(target.triangles, target.positions);
  // At most one split per four triangles (about 20 % off the mean edge); hulls of two poses
  // need 1-4 %.
  if (refine) {
    best.source_splits = planSplits(source, source.triangles.size() / 4);
    best.target_splits = planSplits(target, target.triangles.size() / 4);
  }
  // Each switch from frame 2 to frame f (the first frame is always the source's, the last the
  // target's, so that both ends start from the very vertices of the frames they join), refined
  // to meet there, scored by its largest change of the mean edge from frame to frame (source and
  // target frames included).
  struct Option {
    int first_target;
    std::vector<size_t> splits;
    double worst;
  };
  std::vector<Option> options;
  for (int s = 2; s <= f; ++s) {
    Option o{s, std::vector<size_t>(f + 1, 0), 0};
    std::vector<double> e(f + 2);
    e[0] = edge_first;
    e[f + 1] = edge_last;
    for (int k = 1; k <= f; ++k) e[k] = k < s ? edge_source[k] : edge_target[k];
    if (refine) {
      // Splits can only shorten edges. The schedule is the highest one under every frame's own
      // mean edge whose steps are all at most delta, with the ends fixed: delta is the least that
      // lets the ends be reached (a frame below both ends sets it by its depth over its distance to
      // them), and the schedule at frame k the least of e[j] + delta |k - j|.
      double delta = std::abs(e[f + 1] - e[0]) / (f + 1);
      for (int j = 1; j <= f; ++j)
        delta = std::max({delta, (e[0] - e[j]) / j, (e[f + 1] - e[j]) / (f + 1 - j)});
      std::vector<double> schedule(f + 2);
      for (int k = 0; k <= f + 1; ++k) {
        schedule[k] = e[k];
        for (int j = 0; j <= f + 1; ++j) schedule[k] = std::min(schedule[k], e[j] + delta * std::abs(k - j));
      }
      for (int k = 1; k <= f; ++k) {
        const bool src = k < s;
        const auto& tris = src ? source.triangles : target.triangles;
        const auto& pos = src ? from_source[k] : from_target[k];
        const auto& plan = src ? best.source_splits : best.target_splits;
        o.splits[k] = splitsToMeanEdge(tris, pos, plan, schedule[k], &e[k]);
      }
    }
    for (int k = 1; k <= f + 1; ++k) o.worst = std::max(o.worst, std::abs(e[k] - e[k - 1]));
    options.push_back(std::move(o));
  }
  // The switch with the smallest worst change; of those within 0.5 % of it, the most central
  // (away from the middle one half's mesh is carried further than the other's; on the graphs
  // measured that did not make the change of shape across the switch larger, docs/transitions.md).
  double least = std::numeric_limits<double>::max();
  for (const Option& o : options) least = std::min(least, o.worst);
  const Option* pick = nullptr;
  const double middle = (f + 1) / 2 + 1;
  for (const Option& o : options)
    if (o.worst <= 1.005 * least + 1e-12 &&
        (!pick || std::abs(o.first_target - middle) < std::abs(pick->first_target - middle)))
      pick = &o;
  best.first_target = pick->first_target;
  best.splits = pick->splits;
  return best;
}

TransitionFrames interpolateTransition(const Mesh& source_in, const Mesh& target_in,
                                       const PartPairs& pairs, const TransitionOptions& options) {
  checkPairs(pairs);
  MUGEN_CHECK(options.frames >= 1, "transition", "needs at least one in-between frame");
  const int f = options.frames;
  std::vector<std::vector<std::vector<Vec3>>> steps(f + 2);
  // The skeleton that is written: Eq. 7-10 keeping the source's junctions joined, handed over
  // along the transition to the parts interpolated on their own, which end exactly on the
  // target. Where the two skeletons' topologies disagree (carved hulls thin into different
  // trees) the joined version cannot reach the target: a part starting at a junction starts
  // where its neighbour ends, not where its own target starts, and the last frame missed the
  // target by 13-19 cm (mean over the points) on walk transitions.
  for (int j = 0; j < f + 2; ++j) {
    const double b = easedBlend(static_cast<double>(j) / (f + 1), options.ease);
    steps[j] = interpolateSkeleton(pairs, b);
    const auto free = interpolatePartsFree(pairs, b);
    const float w = static_cast<float>(b * b * (3 - 2 * b));  // the free parts take over gently at both ends
    for (size_t k = 0; k < steps[j].size(); ++k)
      for (size_t p = 0; p < steps[j][k].size(); ++p) steps[j][k][p] = (1 - w) * steps[j][k][p] + w * free[k][p];
  }
  TransitionFrames out;
  for (int k = 1; k <= f; ++k) {
    out.t.push_back(static_cast<double>(k) / (f + 1));
    out.blend.push_back(easedBlend(out.t.back(), options.ease));
    out.skeletons.push_back(skeletonFromParts(steps[k], pairs));
  }
  if (source_in.empty() || target_in.empty()) {
    // Skeleton-only clips (no surface): the transition carries the skeletons alone.
    out.meshes.resize(f);
    return out;
  }
  Mesh source = source_in, target = target_in;
  if (source.normals.size() != source.positions.size()) source.computeNormals();
  if (target.normals.size() != target.positions.size()) target.computeNormals();

  // Both ways: the source carried onto the target for the first half, the target carried back
  // onto the source for the second, so that each half keeps a closed mesh's connectivity and
  // each end of the transition starts from the very vertices of the frame it joins.
  std::vector<std::vector<std::vector<Vec3>>> free_steps(f + 2);
  std::vector<float> blend(f + 2);
  for (int j = 0; j < f + 2; ++j) {
    blend[j] = static_cast<float>(easedBlend(static_cast<double>(j) / (f + 1), options.ease));
    free_steps[j] = interpolatePartsFree(pairs, blend[j]);
  }
  blend.front() = 0;
  blend.back() = 1;
  const SkeletonPath path = makePath(free_steps, blend);
  const OneWayMorph forward(source, target, path, options.morph);
  const OneWayMorph backward(target, source, path.reversed(), options.morph);
  out.unfacing_vertices = forward.unfacing() + backward.unfacing();
  const bool colours = source.colors.size() == source.positions.size() &&
                       target.colors.size() == target.positions.size();
  // Where the connectivity switches, and how the half with the longer edges there is refined.
  // Every frame's positions of both halves first: frame k (1 .. f) carried from the source is
  // the forward morph's step k, carried from the target the backward morph's step f + 1 - k.
  std::vector<std::vector<Vec3>> from_source(f + 1), from_target(f + 1);
  for (int k = 1; k <= f; ++k) {
    from_source[k] = forward.positionsAt(static_cast<size_t>(k));
    from_target[k] = backward.positionsAt(static_cast<size_t>(f + 1 - k));
  }
  const SwitchPlan plan = planSwitch(source, target, from_source, from_target, options.refine);
  out.switch_after = plan.first_target - 1;
  for (int k = 1; k <= f; ++k) {
    const double t = blend[k];
    const bool first_half = k < plan.first_target;
    const Mesh& own = first_half ? source : target;
    const Mesh& other = first_half ? target : source;
    const OneWayMorph& morph = first_half ? forward : backward;
    const double w_other = first_half ? t : 1 - t;  // weight of the other mesh's colour
    Mesh m;
    m.triangles = own.triangles;
    m.positions = first_half ? std::move(from_source[k]) : std::move(from_target[k]);
    m.colors.resize(m.positions.size());
    for (size_t i = 0; i < m.positions.size(); ++i) {
      if (!colours) {
        m.colors[i] = {200, 200, 200};
        continue;
      }
      const Rgb& a = own.colors[i];
      const Rgb& b = other.colors[morph.partner()[i]];
      for (int c = 0; c < 3; ++c)
        m.colors[i][c] = static_cast<uint8_t>(std::lround((1 - w_other) * a[c] + w_other * b[c]));
    }
    if (plan.splits[k] > 0) m = applySplits(m, first_half ? plan.source_splits : plan.target_splits, plan.splits[k]);
    m.computeNormals();
    out.meshes.push_back(std::move(m));
  }
  return out;
}

}  // namespace mugen::transition
