// Transition search (the reference method's Eq. 5): for every ordered pair of clips, a clip with
// itself included, the cost of joining frame i of the source A to frame j of the target B is the
// similarity summed over the window of frame pairs (i+t, j+t), t = -N..N. Costs are reported as
// the mean distance per source skeleton point over the window, in metres, so that the threshold
// is a physical length.
//
// Each frame pair's similarity is computed once and reused by every window on its diagonal.
// Many pairs never need their exact similarity: a cheap lower bound (CylinderBound) is evaluated
// for every pair first, and a pair is matched exactly only while some window containing it can
// still pass the threshold (exact values where known, bounds elsewhere). Windows decided over the
// threshold keep that mix as their (reported) cost, a lower bound of the exact one; windows at or
// under the threshold are exact, so the transitionable frames and transitions are the same as
// with exact costs everywhere.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <cstdlib>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "core/skeleton.h"
#include "preprocess/link/match.h"

namespace mugen::link {

struct ClipSkeletons {
  std::string name;
  std::vector<Skeleton> frames;
  double fps = 30;  // frames per second (turns min_jump_s into frames)
};

struct SearchParams {
  int window = 2;           // N: the window is 2N+1 frame pairs (truncated at clip ends)
  double threshold = 0.07;  // metres: mean distance per source point over the window (docs/linking.md)
  // A window needs its centre pair matchable and at least this many matchable pairs; -1: N+1
  // (which a window truncated by a clip end still has).
  int min_pairs = -1;
  // A clip joined to itself must jump more than this many frames (-1: 2N, so that the two
  // windows do not overlap); nearer pairs are ordinary playback, not transitions.
  int min_self_jump = -1;
  // ... and at least this many seconds along the clip, forward or backward (at the clip's fps,
  // rounded up to whole frames): a shorter jump plays a transition to skip or repeat a moment,
  // a slow-down or a stutter rather than a new motion (docs/linking.md).
  double min_jump_s = 1.0;
  // Transitions are local minima of the window cost within this many frames in both clips
  // (-1: max(1, N)).
  int minimum_radius = -1;
  bool prune = true;  // false: exact similarity for every pair (slow; for checking the pruning)
  MatchParams match;
};

inline constexpr float kNoMatch = std::numeric_limits<float>::infinity();

struct TransitionCandidate {
  int from_clip = -1;
  uint32_t from_frame = 0;
  int to_clip = -1;
  uint32_t to_frame = 0;
  double cost = 0;  // window cost, metres per point
  SkeletonMatch match;  // the centre pair's alignment (target into the source's frame)
};

// One ordered clip pair. Matrices are row-major, rows = source frames, columns = target frames.
struct PairResult {
  int from_clip = -1, to_clip = -1;
  int rows = 0, cols = 0;
  std::vector<float> pair_cost;  // sim(A_i, B_j) / points (Eq. 4 per point); bound where !exact
  std::vector<float> window;     // window cost (metres per point); kNoMatch: no window possible
  std::vector<uint8_t> exact;    // 1: window is exact; 0: it is a lower bound above threshold
  int self_jump = -1;  // clip joined to itself: windows with |i - j| <= this are excluded
  std::vector<uint8_t> transitionable;  // per source frame: some target frame is under threshold
  int transitionable_count = 0;
  std::vector<int> transitions;  // indices into SearchResult::transitions

  float windowAt(int i, int j) const { return window[static_cast<size_t>(i) * cols + j]; }
  bool excluded(int i, int j) const { return self_jump >= 0 && std::abs(i - j) <= self_jump; }
};

struct SearchStats {
  size_t frames = 0;
  size_t frame_pairs = 0;       // all ordered frame pairs
  size_t matchable_pairs = 0;   // both valid with equal part counts
  size_t exact_pairs = 0;       // similarities computed exactly
  size_t windows = 0;           // windows with a matchable centre
  size_t windows_by_bound = 0;  // decided by the lower bound alone
  double seconds_prepare = 0, seconds_bound = 0, seconds_exact = 0, seconds_select = 0;
};

struct SearchResult {
  int clip_count = 0;
  std::vector<PairResult> pairs;  // index from * clip_count + to
  std::vector<TransitionCandidate> transitions;  // sorted by (from, to, from_frame, to_frame)
  SearchStats stats;
  const PairResult& pair(int from, int to) const { return pairs[from * clip_count + to]; }
};

// Called now and then from worker threads with the number of work units just done (of
// searchWorkUnits(clips) in all).
using ProgressFn = std::function<void(size_t)>;
size_t searchWorkUnits(const std::vector<ClipSkeletons>& clips);

SearchResult searchTransitions(const std::vector<ClipSkeletons>& clips, const SearchParams& params,
                               const ProgressFn& progress = {});

// Further exits for a visitor (densifyExits): per ordered clip pair and source frame, the target
// frame of the cheapest window under the threshold, where that pair is not already one of the
// transitions (local minima). Sorted like the transitions; the centre pair matched as theirs.
std::vector<TransitionCandidate> rowMinima(const SearchResult& result, const std::vector<ClipSkeletons>& clips,
                                           const SearchParams& params);

// The brute-force baseline for one window (benchmarks, tests): every pair matched anew with
// yaw steps of `step` radians and no refinement; returns the window cost in metres per point, or
// kNoMatch.
double bruteForceWindowCost(const ClipSkeletons& a, const ClipSkeletons& b, int i, int j,
                            const SearchParams& params, double step);

}  // namespace mugen::link
