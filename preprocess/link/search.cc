#include "preprocess/link/search.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/report.h"

namespace mugen::link {

namespace {

// Per frame-pair state while searching.
enum PairState : uint8_t { kBound = 0, kExact = 2 };

struct Resolved {
  int window, min_pairs, self_jump, radius;
};

Resolved resolve(const SearchParams& p) {
  MUGEN_CHECK(p.window >= 0, "link --window", "the window half-width must be >= 0, not " << p.window);
  MUGEN_CHECK(p.threshold > 0 && std::isfinite(p.threshold), "link --threshold",
              "the threshold must be a positive length in metres, not " << p.threshold);
  MUGEN_CHECK(p.min_jump_s >= 0 && std::isfinite(p.min_jump_s), "link --min-jump",
              "the shortest self-transition must be a non-negative number of seconds, not " << p.min_jump_s);
  Resolved r;
  r.window = p.window;
  r.min_pairs = p.min_pairs < 0 ? p.window + 1 : std::max(1, p.min_pairs);
  r.self_jump = p.min_self_jump < 0 ? 2 * p.window : p.min_self_jump;
  r.radius = p.minimum_radius < 0 ? std::max(1, p.window) : std::max(1, p.minimum_radius);
  return r;
}

// The window cost (metres per source point) around (i, j) from the pair costs, and whether every
// pair in it is exact. kNoMatch when the centre is not matchable or too few pairs are.
float windowCost(const PairResult& p, const std::vector<uint8_t>& state, const int* points,
                 int i, int j, const Resolved& r, bool* all_exact) {
  *all_exact = true;
  if (!std::isfinite(p.pair_cost[static_cast<size_t>(i) * p.cols + j])) return kNoMatch;
  double sum = 0, n = 0;
  int count = 0;
  for (int t = -r.window; t <= r.window; ++t) {
    const int a = i + t, b = j + t;
    if (a < 0 || b < 0 || a >= p.rows || b >= p.cols) continue;
    const size_t k = static_cast<size_t>(a) * p.cols + b;
    const float v = p.pair_cost[k];
    if (!std::isfinite(v)) continue;
    sum += static_cast<double>(v) * points[a];
    n += points[a];
    ++count;
    if (state[k] != kExact) *all_exact = false;
  }
  if (count < r.min_pairs || n <= 0) return kNoMatch;
  return static_cast<float>(sum / n);
}

// Windows with |i - j| <= this are excluded from a clip joined to itself: the two windows would
// overlap, or the jump would be shorter than min_jump_s.
int selfJump(const Resolved& r, const SearchParams& p, const ClipSkeletons& clip) {
  MUGEN_CHECK(clip.fps > 0 && std::isfinite(clip.fps), "clip '" + clip.name + "'",
              "the frame rate must be positive, not " << clip.fps);
  const int frames = static_cast<int>(std::ceil(p.min_jump_s * clip.fps - 1e-9));
  return std::max(r.self_jump, frames - 1);
}

}  // namespace

size_t searchWorkUnits(const std::vector<ClipSkeletons>& clips) {
  // One per target frame (bounds), one per diagonal of every clip pair's matrix (exact matches).
  size_t f = 0, diagonals = 0;
  for (const auto& c : clips) f += c.frames.size();
  for (const auto& a : clips)
    for (const auto& b : clips) {
      const size_t n = a.frames.size() + b.frames.size();
      diagonals += n > 0 ? n - 1 : 0;
    }
  return f + diagonals;
}

SearchResult searchTransitions(const std::vector<ClipSkeletons>& clips, const SearchParams& params,
                               const ProgressFn& progress) {
  const Resolved R = resolve(params);
  const float T = static_cast<float>(params.threshold);
  const int C = static_cast<int>(clips.size());
  SearchResult res;
  res.clip_count = C;
  std::vector<int> offset(C + 1, 0);
  for (int c = 0; c < C; ++c) offset[c + 1] = offset[c] + static_cast<int>(clips[c].frames.size());
  const int F = offset[C];
  std::vector<int> clip_of(F);
  for (int c = 0; c < C; ++c)
    for (int f = offset[c]; f < offset[c + 1]; ++f) clip_of[f] = c;
  res.stats.frames = F;

  // 1. Every frame resampled and centred once.
  Stopwatch sw;
  std::vector<MatchSkeleton> prep(F);
  std::vector<CylinderBound::Source> located(params.prune ? F : 0);
  tbb::parallel_for(tbb::blocked_range<int>(0, F), [&](const tbb::blocked_range<int>& rg) {
    for (int g = rg.begin(); g < rg.end(); ++g) {
      prep[g] = prepareForMatch(clips[clip_of[g]].frames[g - offset[clip_of[g]]], params.match);
      if (params.prune) located[g] = CylinderBound::locate(prep[g]);
    }
  });
  std::vector<int> points(F);
  for (int g = 0; g < F; ++g) points[g] = prep[g].size;
  res.stats.seconds_prepare = sw.seconds();

  res.pairs.resize(static_cast<size_t>(C) * C);
  std::vector<std::vector<uint8_t>> state(res.pairs.size());
  for (int a = 0; a < C; ++a)
    for (int b = 0; b < C; ++b) {
      PairResult& p = res.pairs[a * C + b];
      p.from_clip = a;
      p.to_clip = b;
      p.rows = offset[a + 1] - offset[a];
      p.cols = offset[b + 1] - offset[b];
      p.self_jump = a == b ? selfJump(R, params, clips[a]) : -1;
      const size_t n = static_cast<size_t>(p.rows) * p.cols;
      p.pair_cost.assign(n, kNoMatch);
      p.window.assign(n, kNoMatch);
      p.exact.assign(n, 0);
      state[a * C + b].assign(n, kBound);
      res.stats.frame_pairs += n;
    }

  // 2. The lower bound for every matchable pair (or, unpruned, the exact similarity), one target
  // frame per task so that its bound table is built once and read by every source frame.
  Stopwatch sw_bound;
  tbb::parallel_for(tbb::blocked_range<int>(0, F, 1), [&](const tbb::blocked_range<int>& rg) {
    CylinderBound cb;
    for (int gj = rg.begin(); gj < rg.end(); ++gj) {
      if (!prep[gj].valid) continue;
      const int b = clip_of[gj], j = gj - offset[b];
      if (params.prune) cb.build(prep[gj]);
      for (int gi = 0; gi < F; ++gi) {
        if (!matchable(prep[gi], prep[gj])) continue;
        const int a = clip_of[gi], i = gi - offset[a];
        PairResult& p = res.pairs[a * C + b];
        const size_t k = static_cast<size_t>(i) * p.cols + j;
        if (params.prune) {
          p.pair_cost[k] = static_cast<float>(cb.bound(located[gi]) / prep[gi].size);
        } else {
          p.pair_cost[k] = static_cast<float>(matchSkeletons(prep[gi], prep[gj], params.match).meanCost());
          state[a * C + b][k] = kExact;
        }
      }
      if (progress) progress(1);
    }
  });
  for (const auto& p : res.pairs)
    for (float v : p.pair_cost) res.stats.matchable_pairs += std::isfinite(v) ? 1 : 0;
  res.stats.seconds_bound = sw_bound.seconds();

  // 3. Exact similarities where a window could still pass. Every window lies on one diagonal of
  // its clip pair's matrix, so each diagonal is walked on its own, window by window, with the
  // values known so far (exact where computed, the bound elsewhere). Exact values are never below
  // the bound, so a window over the threshold stays over it, and a window that ends under it had
  // all of its pairs matched exactly. The walk's order is fixed, so the result does not depend on
  // the thread count.
  Stopwatch sw_exact;
  if (params.prune) {
    struct Diagonal {
      int pair, d;
    };
    std::vector<Diagonal> diagonals;
    for (int pi = 0; pi < C * C; ++pi)
      for (int d = -(res.pairs[pi].rows - 1); d < res.pairs[pi].cols; ++d) diagonals.push_back({pi, d});
    tbb::parallel_for(tbb::blocked_range<size_t>(0, diagonals.size(), 16), [&](const tbb::blocked_range<size_t>& rg) {
      for (size_t di = rg.begin(); di < rg.end(); ++di) {
        const int pi = diagonals[di].pair, d = diagonals[di].d;
        PairResult& p = res.pairs[pi];
        auto& st = state[pi];
        const int* pts = points.data() + offset[p.from_clip];
        const int i0 = std::max(0, -d), j0 = i0 + d;
        const int L = std::min(p.rows - i0, p.cols - j0);
        // Window by window along the diagonal: while a window can still pass with what is known,
        // match exactly the last of its pairs still at its bound (the one the most windows still
        // to come share). A window is left either over the threshold (and stays so: exact values
        // are never below their bounds) or with every pair exact. Walking pair by pair instead,
        // matching each pair that some window could still need, matches nearly every pair: the
        // window that starts at a pair has only bounds in it then, and bounds of about half the
        // exact cost rarely exceed the threshold alone.
        bool unused;
        for (int w = 0; w < L; ++w) {
          if (p.excluded(i0 + w, j0 + w)) continue;
          while (windowCost(p, st, pts, i0 + w, j0 + w, R, &unused) <= T) {
            int pick = -1;
            for (int t = std::min(L - 1, w + R.window); t >= std::max(0, w - R.window); --t) {
              const size_t k = static_cast<size_t>(i0 + t) * p.cols + (j0 + t);
              if (std::isfinite(p.pair_cost[k]) && st[k] != kExact) {
                pick = t;
                break;
              }
            }
            if (pick < 0) break;
            const int i = i0 + pick, j = j0 + pick;
            const size_t k = static_cast<size_t>(i) * p.cols + j;
            const int gi = offset[p.from_clip] + i, gj = offset[p.to_clip] + j;
            p.pair_cost[k] = static_cast<float>(matchSkeletons(prep[gi], prep[gj], params.match).meanCost());
            st[k] = kExact;
          }
        }
      }
      if (progress) progress(rg.size());
    });
  } else if (progress) {
    size_t diagonals = 0;
    for (const auto& p : res.pairs) diagonals += p.rows + p.cols > 0 ? p.rows + p.cols - 1 : 0;
    progress(diagonals);
  }
  for (const auto& st : state)
    for (uint8_t s : st) res.stats.exact_pairs += s == kExact ? 1 : 0;
  res.stats.seconds_exact = sw_exact.seconds();

  // 4. Window costs, transitionable frames, and the local minima that become transitions.
  Stopwatch sw_select;
  std::vector<std::vector<TransitionCandidate>> found(C * C);
  tbb::parallel_for(tbb::blocked_range<int>(0, C * C, 1), [&](const tbb::blocked_range<int>& rg) {
    for (int pi = rg.begin(); pi < rg.end(); ++pi) {
      PairResult& p = res.pairs[pi];
      const int* pts = points.data() + offset[p.from_clip];
      for (int i = 0; i < p.rows; ++i)
        for (int j = 0; j < p.cols; ++j) {
          const size_t k = static_cast<size_t>(i) * p.cols + j;
          if (p.excluded(i, j)) continue;
          bool all_exact;
          p.window[k] = windowCost(p, state[pi], pts, i, j, R, &all_exact);
          p.exact[k] = all_exact ? 1 : 0;
        }
      p.transitionable.assign(p.rows, 0);
      for (int i = 0; i < p.rows; ++i)
        for (int j = 0; j < p.cols; ++j) {
          const size_t k = static_cast<size_t>(i) * p.cols + j;
          const float w = p.window[k];
          if (!(w <= T)) continue;
          MUGEN_CHECK(p.exact[k], "transition search", "internal: a window under the threshold is not exact");
          p.transitionable[i] = 1;
          bool minimum = true;
          for (int di = -R.radius; di <= R.radius && minimum; ++di)
            for (int dj = -R.radius; dj <= R.radius; ++dj) {
              const int a = i + di, b = j + dj;
              if ((di == 0 && dj == 0) || a < 0 || b < 0 || a >= p.rows || b >= p.cols) continue;
              const float v = p.window[static_cast<size_t>(a) * p.cols + b];
              // Ties go to the earlier pair so that exactly one of equal neighbours survives.
              if (v < w || (v == w && (a < i || (a == i && b < j)))) {
                minimum = false;
                break;
              }
            }
          if (!minimum) continue;
          TransitionCandidate t;
          t.from_clip = p.from_clip;
          t.from_frame = static_cast<uint32_t>(i);
          t.to_clip = p.to_clip;
          t.to_frame = static_cast<uint32_t>(j);
          t.cost = w;
          t.match = matchSkeletons(prep[offset[p.from_clip] + i], prep[offset[p.to_clip] + j], params.match);
          found[pi].push_back(t);
        }
      p.transitionable_count = static_cast<int>(std::count(p.transitionable.begin(), p.transitionable.end(), 1));
    }
  });
  for (int pi = 0; pi < C * C; ++pi)
    for (auto& t : found[pi]) {
      res.pairs[pi].transitions.push_back(static_cast<int>(res.transitions.size()));
      res.transitions.push_back(std::move(t));
    }
  for (const auto& p : res.pairs)
    for (int i = 0; i < p.rows; ++i)
      for (int j = 0; j < p.cols; ++j) {
        const size_t k = static_cast<size_t>(i) * p.cols + j;
        if (!std::isfinite(p.window[k])) continue;
        ++res.stats.windows;
        if (!p.exact[k]) ++res.stats.windows_by_bound;
      }
  res.stats.seconds_select = sw_select.seconds();
  return res;
}

std::vector<TransitionCandidate> rowMinima(const SearchResult& res, const std::vector<ClipSkeletons>& clips,
                                           const SearchParams& params) {
  const float T = static_cast<float>(params.threshold);
  std::vector<TransitionCandidate> out;
  for (const PairResult& p : res.pairs) {
    std::vector<uint8_t> is_transition(static_cast<size_t>(p.rows) * p.cols, 0);
    for (int t : p.transitions)
      is_transition[static_cast<size_t>(res.transitions[t].from_frame) * p.cols + res.transitions[t].to_frame] = 1;
    for (int i = 0; i < p.rows; ++i) {
      int best = -1;
      for (int j = 0; j < p.cols; ++j) {
        const float w = p.windowAt(i, j);
        if (p.excluded(i, j) || !(w <= T)) continue;
        if (best < 0 || w < p.windowAt(i, best)) best = j;
      }
      if (best < 0 || is_transition[static_cast<size_t>(i) * p.cols + best]) continue;
      TransitionCandidate c;
      c.from_clip = p.from_clip;
      c.from_frame = static_cast<uint32_t>(i);
      c.to_clip = p.to_clip;
      c.to_frame = static_cast<uint32_t>(best);
      c.cost = p.windowAt(i, best);
      out.push_back(c);
    }
  }
  tbb::parallel_for(size_t{0}, out.size(), [&](size_t k) {
    TransitionCandidate& c = out[k];
    c.match = matchSkeletons(prepareForMatch(clips[c.from_clip].frames[c.from_frame], params.match),
                             prepareForMatch(clips[c.to_clip].frames[c.to_frame], params.match), params.match);
  });
  return out;
}

double bruteForceWindowCost(const ClipSkeletons& a, const ClipSkeletons& b, int i, int j,
                            const SearchParams& params, double step) {
  const Resolved R = resolve(params);
  const int rows = static_cast<int>(a.frames.size()), cols = static_cast<int>(b.frames.size());
  MUGEN_CHECK(i >= 0 && i < rows && j >= 0 && j < cols, "brute-force window",
              "frame pair (" << i << ", " << j << ") outside " << rows << " x " << cols);
  double sum = 0, n = 0;
  int count = 0;
  for (int t = -R.window; t <= R.window; ++t) {
    const int fa = i + t, fb = j + t;
    if (fa < 0 || fb < 0 || fa >= rows || fb >= cols) continue;
    const MatchSkeleton sa = prepareForMatch(a.frames[fa], params.match);
    const MatchSkeleton sb = prepareForMatch(b.frames[fb], params.match);
    const SkeletonMatch m = matchSkeletonsBruteForce(sa, sb, step);
    if (!m.matched) {
      if (t == 0) return kNoMatch;
      continue;
    }
    sum += m.cost;
    n += m.points;
    ++count;
  }
  if (count < R.min_pairs || n <= 0) return kNoMatch;
  return sum / n;
}

}  // namespace mugen::link
