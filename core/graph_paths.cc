#include "core/graph_paths.h"

#include <deque>
#include <limits>
#include <queue>

namespace mugen {

std::vector<std::vector<std::vector<int>>> transitionsByFrame(const MotionGraph& graph) {
  std::vector<std::vector<std::vector<int>>> out(graph.clips.size());
  for (size_t c = 0; c < graph.clips.size(); ++c) out[c].resize(graph.clips[c].frames);
  for (size_t i = 0; i < graph.transitions.size(); ++i) {
    const Transition& t = graph.transitions[i];
    if (t.from_clip < 0 || static_cast<size_t>(t.from_clip) >= graph.clips.size()) continue;
    if (t.from_frame >= graph.clips[t.from_clip].frames) continue;
    out[t.from_clip][t.from_frame].push_back(static_cast<int>(i));
  }
  return out;
}

namespace {

struct Edge {
  uint32_t to;
  int32_t cost;
};

}  // namespace

GraphPaths computeGraphPaths(const MotionGraph& graph, const std::vector<bool>& excluded) {
  const size_t nclips = graph.clips.size();
  auto isExcluded = [&](int c) {
    return c < 0 || static_cast<size_t>(c) >= nclips ||
           (!excluded.empty() && excluded[static_cast<size_t>(c)]);
  };

  // Flatten states (c, f) to ids.
  std::vector<uint32_t> base(nclips + 1, 0);
  for (size_t c = 0; c < nclips; ++c) base[c + 1] = base[c] + graph.clips[c].frames;
  const uint32_t n = base[nclips];
  std::vector<std::vector<Edge>> succ(n), pred(n);
  auto addEdge = [&](uint32_t a, uint32_t b, int32_t cost) {
    succ[a].push_back({b, cost});
    pred[b].push_back({a, cost});
  };
  for (size_t c = 0; c < nclips; ++c) {
    if (isExcluded(static_cast<int>(c))) continue;
    for (uint32_t f = 0; f + 1 < graph.clips[c].frames; ++f) addEdge(base[c] + f, base[c] + f + 1, 1);
  }
  for (const Transition& t : graph.transitions) {
    if (isExcluded(t.from_clip) || isExcluded(t.to_clip)) continue;
    if (t.from_frame >= graph.clips[t.from_clip].frames) continue;
    if (t.to_frame >= graph.clips[t.to_clip].frames) continue;
    addEdge(base[t.from_clip] + t.from_frame, base[t.to_clip] + t.to_frame,
            static_cast<int32_t>(t.length) + 1);
  }

  // Alive: repeatedly strip states whose successors are all dead (a state with no successor is
  // dead). What remains has an endless path.
  std::vector<uint8_t> alive(n, 1);
  std::vector<uint32_t> live_out(n);
  std::deque<uint32_t> queue;
  for (uint32_t s = 0; s < n; ++s) {
    live_out[s] = static_cast<uint32_t>(succ[s].size());
    if (live_out[s] == 0) {
      alive[s] = 0;
      queue.push_back(s);
    }
  }
  while (!queue.empty()) {
    const uint32_t s = queue.front();
    queue.pop_front();
    for (const Edge& e : pred[s]) {
      if (alive[e.to] && --live_out[e.to] == 0) {
        alive[e.to] = 0;
        queue.push_back(e.to);
      }
    }
  }

  GraphPaths paths;
  paths.alive.resize(nclips);
  paths.wait.resize(nclips);
  for (size_t c = 0; c < nclips; ++c) {
    paths.alive[c].assign(alive.begin() + base[c], alive.begin() + base[c + 1]);
    paths.wait[c].assign(graph.clips[c].frames, std::vector<int32_t>(nclips, -1));
  }

  // For each target clip d: multi-source Dijkstra backwards from all alive frames of d, over
  // alive states only (a path through a dead state would strand the player).
  constexpr int64_t kInf = std::numeric_limits<int64_t>::max();
  std::vector<int64_t> dist(n);
  for (size_t d = 0; d < nclips; ++d) {
    if (isExcluded(static_cast<int>(d))) continue;
    std::fill(dist.begin(), dist.end(), kInf);
    using Item = std::pair<int64_t, uint32_t>;
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> pq;
    for (uint32_t f = 0; f < graph.clips[d].frames; ++f) {
      const uint32_t s = base[d] + f;
      if (!alive[s]) continue;
      dist[s] = 0;
      pq.push({0, s});
    }
    while (!pq.empty()) {
      auto [ds, s] = pq.top();
      pq.pop();
      if (ds != dist[s]) continue;
      for (const Edge& e : pred[s]) {
        if (!alive[e.to]) continue;
        const int64_t nd = ds + e.cost;
        if (nd < dist[e.to]) {
          dist[e.to] = nd;
          pq.push({nd, e.to});
        }
      }
    }
    for (size_t c = 0; c < nclips; ++c)
      for (uint32_t f = 0; f < graph.clips[c].frames; ++f) {
        const int64_t v = dist[base[c] + f];
        paths.wait[c][f][d] = v == kInf ? -1 : static_cast<int32_t>(v);
      }
  }
  return paths;
}

}  // namespace mugen
