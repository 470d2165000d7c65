#include "preprocess/link/graph_build.h"

#include <algorithm>
#include <cstdint>
#include <limits>
#include <map>
#include <queue>
#include <set>
#include <tuple>
#include <cmath>

#include "core/error.h"

namespace mugen::link {

namespace {

// Frames of all clips numbered consecutively.
struct FrameIndex {
  std::vector<int> offset;
  explicit FrameIndex(const MotionGraph& g) : offset(g.clips.size() + 1, 0) {
    for (size_t c = 0; c < g.clips.size(); ++c) offset[c + 1] = offset[c] + static_cast<int>(g.clips[c].frames);
  }
  int total() const { return offset.back(); }
  int id(int clip, uint32_t frame) const { return offset[clip] + static_cast<int>(frame); }
};

void checkTransitions(const MotionGraph& g) {
  for (size_t t = 0; t < g.transitions.size(); ++t) {
    const Transition& tr = g.transitions[t];
    MUGEN_CHECK(tr.from_clip >= 0 && tr.from_clip < static_cast<int>(g.clips.size()) && tr.to_clip >= 0 &&
                    tr.to_clip < static_cast<int>(g.clips.size()),
                "motion graph transition " + std::to_string(t), "clip index out of range");
    MUGEN_CHECK(tr.from_frame < g.clips[tr.from_clip].frames && tr.to_frame < g.clips[tr.to_clip].frames,
                "motion graph transition " + std::to_string(t), "frame index out of range");
  }
}

}  // namespace

std::vector<TransitionCandidate> selectTransitions(const std::vector<TransitionCandidate>& candidates,
                                                   const TransitionSelection& sel) {
  const std::vector<char> keep = selectTransitionMask(candidates, sel);
  std::vector<TransitionCandidate> out;
  for (size_t i = 0; i < candidates.size(); ++i)
    if (keep[i]) out.push_back(candidates[i]);
  return out;
}

std::vector<char> selectTransitionMask(const std::vector<TransitionCandidate>& candidates,
                                       const TransitionSelection& sel) {
  MUGEN_CHECK(sel.per_pair >= 0 && sel.spacing >= 0, "transition selection",
              "per_pair (" << sel.per_pair << ") and spacing (" << sel.spacing << ") must not be negative");
  if (sel.per_pair == 0) return std::vector<char>(candidates.size(), 1);
  std::vector<size_t> order(candidates.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  // Cheapest first; equal costs in the candidates' order, so the result is deterministic.
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return candidates[a].cost < candidates[b].cost; });
  std::map<std::pair<int, int>, std::vector<uint32_t>> kept_frames;
  std::vector<char> keep(candidates.size(), 0);
  for (size_t i : order) {
    const TransitionCandidate& c = candidates[i];
    auto& frames = kept_frames[{c.from_clip, c.to_clip}];
    if (static_cast<int>(frames.size()) >= sel.per_pair) continue;
    const bool spaced = std::all_of(frames.begin(), frames.end(), [&](uint32_t f) {
      return std::abs(static_cast<int64_t>(f) - static_cast<int64_t>(c.from_frame)) >= sel.spacing;
    });
    if (!spaced) continue;
    frames.push_back(c.from_frame);
    keep[i] = 1;
  }
  return keep;
}

MotionGraph assembleGraph(const std::vector<GraphClip>& clips,
                          const std::vector<TransitionCandidate>& candidates) {
  MotionGraph g;
  g.clips = clips;
  for (const auto& c : candidates) {
    Transition t;
    t.from_clip = c.from_clip;
    t.from_frame = c.from_frame;
    t.to_clip = c.to_clip;
    t.to_frame = c.to_frame;
    t.cost = c.cost;
    // The match aligns the skeletons' centroids in 3-D (Eq. 2-3), which is right for comparing
    // poses; for playing the target clip on, only the horizontal part is kept, so that both clips
    // stand on the studio floor (a crouch's centroid is lower than a stand's, and matching them
    // must not sink the standing clip into the floor or lift the crouch off it). The transition
    // clip carries the body between the two heights.
    t.translation = Eigen::Vector3d(c.match.translation.x(), c.match.translation.y(), 0.0);
    t.yaw = c.match.yaw;
    g.transitions.push_back(t);
  }
  checkTransitions(g);
  return g;
}

std::vector<std::vector<int>> frameComponents(const MotionGraph& g, int* component_count) {
  checkTransitions(g);
  const FrameIndex fi(g);
  const int V = fi.total();
  std::vector<std::vector<int>> out_edges(V);
  for (size_t c = 0; c < g.clips.size(); ++c)
    for (uint32_t f = 0; f + 1 < g.clips[c].frames; ++f)
      out_edges[fi.id(static_cast<int>(c), f)].push_back(fi.id(static_cast<int>(c), f + 1));
  for (const Transition& t : g.transitions)
    out_edges[fi.id(t.from_clip, t.from_frame)].push_back(fi.id(t.to_clip, t.to_frame));

  // Tarjan's algorithm without recursion: clips can be long and a frame chain is a deep path.
  std::vector<int> index(V, -1), low(V, 0), comp(V, -1);
  std::vector<char> on_stack(V, 0);
  std::vector<int> stack;
  std::vector<std::pair<int, size_t>> call;  // vertex, next edge
  int counter = 0, components = 0;
  for (int s = 0; s < V; ++s) {
    if (index[s] >= 0) continue;
    call.push_back({s, 0});
    index[s] = low[s] = counter++;
    stack.push_back(s);
    on_stack[s] = 1;
    while (!call.empty()) {
      auto& [v, e] = call.back();
      if (e < out_edges[v].size()) {
        const int w = out_edges[v][e++];
        if (index[w] < 0) {
          index[w] = low[w] = counter++;
          stack.push_back(w);
          on_stack[w] = 1;
          call.push_back({w, 0});
        } else if (on_stack[w]) {
          low[v] = std::min(low[v], index[w]);
        }
        continue;
      }
      const int done = v;
      call.pop_back();
      if (!call.empty()) low[call.back().first] = std::min(low[call.back().first], low[done]);
      if (low[done] == index[done]) {
        for (;;) {
          const int w = stack.back();
          stack.pop_back();
          on_stack[w] = 0;
          comp[w] = components;
          if (w == done) break;
        }
        ++components;
      }
    }
  }
  if (component_count) *component_count = components;
  std::vector<std::vector<int>> per_clip(g.clips.size());
  for (size_t c = 0; c < g.clips.size(); ++c)
    per_clip[c].assign(comp.begin() + fi.offset[c], comp.begin() + fi.offset[c + 1]);
  return per_clip;
}

SccSummary pruneToLargestScc(MotionGraph& g) {
  SccSummary s;
  int count = 0;
  const auto comp = frameComponents(g, &count);
  std::vector<size_t> size(count, 0);
  for (const auto& c : comp)
    for (int id : c) ++size[id];
  for (const auto& c : comp) s.frames_total += c.size();
  s.transition_map.assign(g.transitions.size(), -1);
  if (count == 0) {
    s.clips_dropped = g.clips.size();
    for (const auto& c : g.clips) s.dropped_clips.push_back(c.name);
    s.transitions_dropped = g.transitions.size();
    g.clips.clear();
    g.transitions.clear();
    g.loops.clear();
    g.wait.clear();
    return s;
  }
  // The largest component by frames; ties go to the one holding the earliest frame (components
  // are numbered in a fixed order, so the choice does not vary between runs).
  int best = 0;
  for (int k = 1; k < count; ++k)
    if (size[k] > size[best]) best = k;
  s.frames_kept = size[best];

  std::vector<int> clip_map(g.clips.size(), -1);
  std::vector<GraphClip> clips;
  for (size_t c = 0; c < g.clips.size(); ++c) {
    if (std::find(comp[c].begin(), comp[c].end(), best) != comp[c].end()) {
      clip_map[c] = static_cast<int>(clips.size());
      clips.push_back(g.clips[c]);
    } else {
      s.dropped_clips.push_back(g.clips[c].name);
    }
  }
  std::vector<Transition> kept;
  for (size_t t = 0; t < g.transitions.size(); ++t) {
    const Transition& tr = g.transitions[t];
    if (comp[tr.from_clip][tr.from_frame] != best || comp[tr.to_clip][tr.to_frame] != best) continue;
    Transition n = tr;
    n.from_clip = clip_map[tr.from_clip];
    n.to_clip = clip_map[tr.to_clip];
    s.transition_map[t] = static_cast<int>(kept.size());
    kept.push_back(n);
  }
  s.clips_dropped = g.clips.size() - clips.size();
  s.transitions_dropped = g.transitions.size() - kept.size();
  g.clips = std::move(clips);
  g.transitions = std::move(kept);
  g.loops.clear();
  g.wait.clear();
  return s;
}

void computeWaits(MotionGraph& g) {
  checkTransitions(g);
  const FrameIndex fi(g);
  const int V = fi.total();
  const int C = static_cast<int>(g.clips.size());
  // Edges reversed: from each frame back to the frames that reach it, with their cost.
  std::vector<std::vector<std::pair<int, int32_t>>> in_edges(V);
  for (int c = 0; c < C; ++c)
    for (uint32_t f = 0; f + 1 < g.clips[c].frames; ++f) in_edges[fi.id(c, f + 1)].push_back({fi.id(c, f), 1});
  for (const Transition& t : g.transitions)
    in_edges[fi.id(t.to_clip, t.to_frame)].push_back(
        {fi.id(t.from_clip, t.from_frame), static_cast<int32_t>(t.length) + 1});

  g.wait.assign(C, {});
  for (int c = 0; c < C; ++c) g.wait[c].assign(g.clips[c].frames, std::vector<int32_t>(C, -1));
  constexpr int64_t kInf = std::numeric_limits<int64_t>::max();
  std::vector<int64_t> dist(V);
  for (int d = 0; d < C; ++d) {
    // Dijkstra from every frame of d at once, over the reversed edges.
    std::fill(dist.begin(), dist.end(), kInf);
    using Item = std::pair<int64_t, int>;
    std::priority_queue<Item, std::vector<Item>, std::greater<>> q;
    for (int v = fi.offset[d]; v < fi.offset[d + 1]; ++v) {
      dist[v] = 0;
      q.push({0, v});
    }
    while (!q.empty()) {
      const auto [dv, v] = q.top();
      q.pop();
      if (dv != dist[v]) continue;
      for (const auto& [u, w] : in_edges[v])
        if (dv + w < dist[u]) {
          dist[u] = dv + w;
          q.push({dist[u], u});
        }
    }
    for (int c = 0; c < C; ++c)
      for (uint32_t f = 0; f < g.clips[c].frames; ++f) {
        const int64_t v = dist[fi.id(c, f)];
        g.wait[c][f][d] = v == kInf ? -1 : static_cast<int32_t>(std::min<int64_t>(v, INT32_MAX));
      }
  }
}

void findLoops(MotionGraph& g) {
  g.loops.clear();
  for (size_t t = 0; t < g.transitions.size(); ++t) {
    const Transition& tr = g.transitions[t];
    if (tr.from_clip == tr.to_clip && tr.to_frame <= tr.from_frame)
      g.loops.push_back(Loop{tr.from_clip, static_cast<int>(t)});
  }
}

}  // namespace mugen::link

namespace mugen::link {

namespace {

// The largest strongly connected component's frames of a (pruned) graph, per clip.
std::vector<std::vector<char>> largestComponent(const MotionGraph& g) {
  int count = 0;
  const auto comp = frameComponents(g, &count);
  std::vector<size_t> size(count, 0);
  for (const auto& c : comp)
    for (int id : c) ++size[id];
  int best = 0;
  for (int k = 1; k < count; ++k)
    if (size[k] > size[best]) best = k;
  std::vector<std::vector<char>> in(g.clips.size());
  for (size_t c = 0; c < g.clips.size(); ++c)
    for (int id : comp[c]) in[c].push_back(id == best && count > 0);
  return in;
}

}  // namespace

WaitSummary summariseWaits(const MotionGraph& g) {
  WaitSummary s;
  if (g.wait.empty()) return s;
  const auto in = largestComponent(g);
  std::vector<int> all;
  for (size_t c = 0; c < g.clips.size(); ++c)
    for (uint32_t f = 0; f < g.clips[c].frames; ++f) {
      if (!in[c][f]) continue;
      for (size_t d = 0; d < g.clips.size(); ++d)
        if (d != c && g.wait[c][f][d] >= 0) all.push_back(g.wait[c][f][d]);
    }
  s.count = all.size();
  if (all.empty()) return s;
  std::sort(all.begin(), all.end());
  s.worst_frames = all.back();
  const size_t n = all.size();
  s.median_frames = n % 2 ? all[n / 2] : 0.5 * (all[n / 2 - 1] + all[n / 2]);
  return s;
}

ExitDensityResult densifyExits(const std::vector<GraphClip>& clips, const std::vector<TransitionCandidate>& candidates,
                               const std::vector<uint32_t>& lengths, double max_wait_s, std::vector<char>* keep) {
  MUGEN_CHECK(lengths.size() == candidates.size() && keep->size() == candidates.size(), "exit density",
              "internal: " << lengths.size() << " lengths and " << keep->size() << " marks for " << candidates.size()
                           << " candidates");
  MUGEN_CHECK(max_wait_s >= 0 && std::isfinite(max_wait_s), "link --max-wait",
              "the longest wait must be a non-negative number of seconds, not " << max_wait_s);
  ExitDensityResult r;
  std::set<std::tuple<int, uint32_t, int>> hopeless;  // (clip, frame, clip wanted), original indices
  for (;;) {
    std::vector<TransitionCandidate> kept;
    std::vector<uint32_t> kept_len;
    for (size_t i = 0; i < candidates.size(); ++i)
      if ((*keep)[i]) {
        kept.push_back(candidates[i]);
        kept_len.push_back(lengths[i]);
      }
    MotionGraph g = assembleGraph(clips, kept);
    for (size_t t = 0; t < g.transitions.size(); ++t) g.transitions[t].length = kept_len[t];
    pruneToLargestScc(g);
    if (g.clips.empty()) return r;
    computeWaits(g);
    std::vector<int> original(g.clips.size()), pruned(clips.size(), -1);
    for (size_t c = 0; c < g.clips.size(); ++c)
      for (size_t o = 0; o < clips.size(); ++o)
        if (clips[o].name == g.clips[c].name) original[c] = static_cast<int>(o), pruned[o] = static_cast<int>(c);
    const auto in = largestComponent(g);
    // The waits over the limit, longest first (ties in frame order).
    struct Over {
      int wait, c, d;
      uint32_t f;
    };
    std::vector<Over> over;
    for (size_t c = 0; c < g.clips.size(); ++c) {
      const int limit = static_cast<int>(std::floor(max_wait_s * g.clips[c].fps + 1e-9));
      for (uint32_t f = 0; f < g.clips[c].frames; ++f) {
        if (!in[c][f]) continue;
        for (size_t d = 0; d < g.clips.size(); ++d)
          if (d != c && g.wait[c][f][d] > limit)
            over.push_back({g.wait[c][f][d], static_cast<int>(c), static_cast<int>(d), f});
      }
    }
    std::stable_sort(over.begin(), over.end(), [](const Over& x, const Over& y) { return x.wait > y.wait; });
    const WaitSummary ws = summariseWaits(g);
    r.worst_wait_frames = ws.worst_frames;
    r.median_wait_frames = ws.median_frames;
    r.waits_over = over.size();
    int pick = -1;
    for (const Over& o : over) {
      if (hopeless.count({original[o.c], o.f, original[o.d]})) continue;
      // The candidate leaving clip o.c at or after frame o.f that gets clip o.d playing soonest.
      int64_t best = o.wait;
      for (size_t i = 0; i < candidates.size(); ++i) {
        const TransitionCandidate& k = candidates[i];
        if ((*keep)[i] || k.from_clip != original[o.c] || k.from_frame < o.f) continue;
        const int to = pruned[k.to_clip];
        if (to < 0 || !in[to][k.to_frame]) continue;
        const int rest = g.wait[to][k.to_frame][o.d];
        if (rest < 0) continue;
        const int64_t w = static_cast<int64_t>(k.from_frame - o.f) + lengths[i] + 1 + rest;
        if (w < best || (w == best && pick >= 0 && k.cost < candidates[pick].cost)) {
          best = w;
          pick = static_cast<int>(i);
        }
      }
      if (pick >= 0) break;
      hopeless.insert({original[o.c], o.f, original[o.d]});
    }
    if (pick < 0) return r;
    (*keep)[pick] = 1;
    ++r.added;
  }
}

}  // namespace mugen::link
