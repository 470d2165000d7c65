// Linking at scale: all ordered pairs of 20 clips x 300 frames (skeletons of about 100 resampled
// points), and the brute-force baseline (1-degree yaw steps, every window's pairs matched anew)
// on a subset of the same windows, in the same run. Bar: the full search <= 10 s on
// 2 cores. Not met: 151 s (28 M exact matches of 36 M pairs). 16 M windows are
// under the threshold and each needs its centre pair's exact similarity. One banded evaluation
// costs 0.66 us, so even one evaluation in each of the two basins the best yaw jumps between is
// 13.3 s on 2 cores with the bound and the selection (docs/linking.md, section 6).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdlib>
#include <cmath>
#include <numbers>
#include <random>

#include "preprocess/link/search.h"
#include "tests/preprocess/link/stick_figure.h"

namespace {

using namespace mugen;

constexpr int kClips = 20;
// MUGEN_LINK_BENCH_FRAMES shortens the clips for a quick look; the bar is for 300.
const int kFrames = [] {
  const char* e = std::getenv("MUGEN_LINK_BENCH_FRAMES");
  return e ? std::max(10, std::atoi(e)) : 300;
}();

link::SearchParams params() {
  link::SearchParams p;
  p.match.sample_rate = 5;  // about 100 resampled points on the 4.7 m stick figure
  // MUGEN_LINK_BENCH_THRESHOLD (metres) shows how the time follows the share of windows under the
  // threshold; the bar is for the default.
  if (const char* e = std::getenv("MUGEN_LINK_BENCH_THRESHOLD")) p.threshold = std::atof(e);
  return p;
}

const std::vector<link::ClipSkeletons>& clips() {
  static const std::vector<link::ClipSkeletons> c = [] {
    std::vector<link::ClipSkeletons> out;
    std::mt19937 rng(42);
    std::uniform_real_distribution<double> u(0, 1);
    const test::Motion motions[] = {test::Motion::kIdle, test::Motion::kWalk, test::Motion::kWave,
                                    test::Motion::kJump, test::Motion::kCrouch};
    for (int k = 0; k < kClips; ++k) {
      test::StickParams p;
      p.motion = motions[k % 5];
      p.tempo = 0.8 + 0.4 * u(rng);
      p.amplitude = 0.8 + 0.4 * u(rng);
      p.yaw = 2 * std::numbers::pi * u(rng);
      p.phase = 3 * u(rng);
      p.noise = 0.003;
      p.seed = k + 1;
      out.push_back(test::stickClip(std::string(test::motionName(p.motion)) + std::to_string(k / 5), p, kFrames));
    }
    return out;
  }();
  return c;
}

const link::SearchResult* g_result = nullptr;

void BM_LinkAllPairs(benchmark::State& state) {
  const auto& c = clips();
  static link::SearchResult r;
  for (auto _ : state) {
    r = link::searchTransitions(c, params());
    benchmark::DoNotOptimize(r.transitions.data());
  }
  g_result = &r;
  int points = 0;
  for (int f = 0; f < 10; ++f) points += link::prepareForMatch(c[f].frames[0], params().match).size;
  state.counters["points_per_skeleton"] = points / 10.0;
  state.counters["frame_pairs"] = static_cast<double>(r.stats.frame_pairs);
  state.counters["exact_pairs"] = static_cast<double>(r.stats.exact_pairs);
  state.counters["exact_fraction"] = static_cast<double>(r.stats.exact_pairs) / r.stats.frame_pairs;
  state.counters["transitions"] = static_cast<double>(r.transitions.size());
  state.counters["s_bound"] = r.stats.seconds_bound;
  state.counters["s_exact"] = r.stats.seconds_exact;
  state.counters["s_select"] = r.stats.seconds_select;
  double pct = 0;
  int n = 0;
  for (const auto& p : r.pairs)
    if (p.from_clip != p.to_clip) pct += 100.0 * p.transitionable_count / p.rows, ++n;
  state.counters["transitionable_pct"] = pct / n;
  // Windows under the threshold must have exact similarities for all their pairs: no bound can
  // spare them, so they set the floor on the exact work.
  size_t under = 0;
  for (const auto& p : r.pairs)
    for (size_t k = 0; k < p.window.size(); ++k) under += p.exact[k] && p.window[k] <= params().threshold;
  state.counters["windows_under_threshold"] = static_cast<double>(under);
  state.counters["windows_under_fraction"] = static_cast<double>(under) / r.stats.frame_pairs;
  state.counters["us_per_exact_pair_2cores"] = 1e6 * r.stats.seconds_exact / std::max<size_t>(1, r.stats.exact_pairs);
}
BENCHMARK(BM_LinkAllPairs)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

// The baseline on a subset: windows drawn at random, half of them among the transitions found.
void BM_BruteForceSubset(benchmark::State& state) {
  const auto& c = clips();
  if (!g_result) {
    state.SkipWithError("run BM_LinkAllPairs first");
    return;
  }
  const link::SearchParams sp = params();
  std::mt19937 rng(7);
  struct W { int a, b, i, j; };
  std::vector<W> windows;
  for (int k = 0; k < 12; ++k)
    windows.push_back({static_cast<int>(rng() % kClips), static_cast<int>(rng() % kClips),
                       static_cast<int>(rng() % kFrames), static_cast<int>(rng() % kFrames)});
  for (int k = 0; k < 12 && !g_result->transitions.empty(); ++k) {
    const auto& t = g_result->transitions[rng() % g_result->transitions.size()];
    windows.push_back({t.from_clip, t.to_clip, static_cast<int>(t.from_frame), static_cast<int>(t.to_frame)});
  }
  double worst_gap = 0;  // fast exact window minus brute force, relative (negative: fast better)
  int disagreements = 0;
  for (auto _ : state) {
    for (const W& w : windows) {
      const double brute = link::bruteForceWindowCost(c[w.a], c[w.b], w.i, w.j, sp, std::numbers::pi / 180);
      const auto& p = g_result->pair(w.a, w.b);
      const size_t k = static_cast<size_t>(w.i) * p.cols + w.j;
      const double fast = p.window[k];
      if (p.excluded(w.i, w.j) || !std::isfinite(brute)) continue;
      if (p.exact[k]) worst_gap = std::max(worst_gap, (fast - brute) / brute);
      // Decided by the bound: the brute force must agree that the window is over threshold.
      if (!p.exact[k] && brute <= sp.threshold) ++disagreements;
      if (p.exact[k] && (fast <= sp.threshold) != (brute <= sp.threshold)) ++disagreements;
    }
  }
  state.counters["windows"] = static_cast<double>(windows.size());
  state.counters["worst_rel_gap_fast_minus_brute"] = worst_gap;
  state.counters["threshold_disagreements"] = disagreements;
  state.counters["s_per_window"] = benchmark::Counter(static_cast<double>(windows.size()),
                                                      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["windows_total"] = static_cast<double>(g_result->stats.windows);
}
BENCHMARK(BM_BruteForceSubset)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
