#include "preprocess/link/search.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include "core/error.h"

#include <cmath>
#include <numbers>

#include "tests/preprocess/link/stick_figure.h"

namespace mugen::link {
namespace {

using test::Motion;
using test::StickParams;

constexpr double kDeg = std::numbers::pi / 180;

// A clip and the same motion started k frames later: every frame i of the first matches frame
// i - k of the second exactly, so that diagonal has zero cost and holds the transitions.
TEST(LinkSearch, ShiftedCopyIsFoundAtZeroCost) {
  StickParams p;
  p.motion = Motion::kCrouch;  // one slow squat: no frame repeats within 40 frames
  p.noise = 0.002;
  const int k = 7;
  const auto a = test::stickClip("a", p, 40);
  const auto b = test::stickClip("b", p, 40, k);  // b[j] == a[j + k]
  SearchParams sp;
  const SearchResult r = searchTransitions({a, b}, sp);
  const PairResult& ab = r.pair(0, 1);
  for (int i = k; i < 40; ++i) EXPECT_NEAR(ab.windowAt(i, i - k), 0, 1e-5) << "frame " << i;
  // The best window of every row of a that has a partner is on the shifted diagonal.
  for (int i = k + 2; i < 38; ++i) {
    int best = 0;
    for (int j = 1; j < ab.cols; ++j)
      if (ab.windowAt(i, j) < ab.windowAt(i, best)) best = j;
    EXPECT_EQ(best, i - k) << "row " << i;
  }
  bool found = false;
  for (int t : ab.transitions) {
    const TransitionCandidate& c = r.transitions[t];
    if (static_cast<int>(c.from_frame) - static_cast<int>(c.to_frame) == k) {
      found = true;
      EXPECT_NEAR(c.cost, 0, 1e-5);
      EXPECT_NEAR(c.match.yaw, 0, 1e-3);
    }
  }
  EXPECT_TRUE(found);
  for (int i = k; i < 40; ++i) EXPECT_TRUE(ab.transitionable[i]) << "frame " << i;
}

TEST(LinkSearch, RotatedClipLinksWithThatRotation) {
  StickParams p;
  p.motion = Motion::kWave;
  const auto a = test::stickClip("a", p, 20);
  for (const double theta_deg : {33.0, -120.0}) {
    auto b = a;
    b.name = "b";
    for (auto& s : b.frames) s = test::turned(s, theta_deg * kDeg, Eigen::Vector3f(2, 1, 0));
    const SearchResult r = searchTransitions({a, b}, SearchParams{});
    const PairResult& ab = r.pair(0, 1);
    ASSERT_FALSE(ab.transitions.empty());
    for (int t : ab.transitions) {
      const TransitionCandidate& c = r.transitions[t];
      EXPECT_NEAR(std::remainder(c.match.yaw + theta_deg * kDeg, 2 * std::numbers::pi), 0, 1 * kDeg);
    }
    for (int t : r.pair(1, 0).transitions)
      EXPECT_NEAR(std::remainder(r.transitions[t].match.yaw - theta_deg * kDeg, 2 * std::numbers::pi), 0, 1 * kDeg);
  }
}

TEST(LinkSearch, DifferentPartCountsNeverLink) {
  StickParams p;
  const auto a = test::stickClip("a", p, 15);
  auto b = a;
  b.name = "b";
  for (auto& s : b.frames) s.parts.pop_back();
  const SearchResult r = searchTransitions({a, b}, SearchParams{});
  EXPECT_TRUE(r.pair(0, 1).transitions.empty());
  EXPECT_TRUE(r.pair(1, 0).transitions.empty());
  EXPECT_EQ(r.pair(0, 1).transitionable_count, 0);
  for (float w : r.pair(0, 1).window) EXPECT_FALSE(std::isfinite(w));
}

TEST(LinkSearch, FailedFrameIsNeverAnEndpoint) {
  StickParams p;
  p.motion = Motion::kIdle;
  auto a = test::stickClip("a", p, 30);
  a.frames[12].valid = false;
  auto b = a;
  b.name = "b";
  const SearchResult r = searchTransitions({a, b}, SearchParams{});
  for (const auto& t : r.transitions) {
    EXPECT_FALSE(t.from_clip == 0 && t.from_frame == 12);
    EXPECT_FALSE(t.to_clip == 0 && t.to_frame == 12);
    EXPECT_FALSE(t.from_clip == 1 && t.from_frame == 12);
  }
  EXPECT_FALSE(r.pair(0, 1).transitionable[12]);
  EXPECT_TRUE(r.pair(0, 1).transitionable[13]);  // a neighbour's window just leaves it out
}

TEST(LinkSearch, SelfLinksSkipTheDiagonal) {
  StickParams p;
  p.motion = Motion::kWalk;
  const auto a = test::stickClip("a", p, 60);
  SearchParams sp;
  const SearchResult r = searchTransitions({a}, sp);
  const PairResult& aa = r.pair(0, 0);
  ASSERT_FALSE(aa.transitions.empty());  // a stride later the walk repeats
  for (int t : aa.transitions) {
    const auto& c = r.transitions[t];
    EXPECT_GT(std::abs(static_cast<int>(c.from_frame) - static_cast<int>(c.to_frame)), 2 * sp.window);
  }
}

// No transition from a clip to itself moves less than min_jump_s along it, either way; with no
// minimum, the walk's shorter jumps (a stride) are found.
TEST(LinkSearch, SelfTransitionsJumpAtLeastTheMinimum) {
  StickParams p;
  p.motion = Motion::kWalk;
  p.fps = 30;
  const auto a = test::stickClip("a", p, 90);
  SearchParams none;
  none.min_jump_s = 0;
  const SearchResult short_jumps = searchTransitions({a}, none);
  int shortest = 1 << 30;
  for (const auto& c : short_jumps.transitions)
    shortest = std::min(shortest, std::abs(static_cast<int>(c.from_frame) - static_cast<int>(c.to_frame)));
  ASSERT_LT(shortest, 30) << "the walk repeats within a second; the test needs that";
  for (const double jump_s : {1.0, 1.5}) {
    SearchParams sp;
    sp.min_jump_s = jump_s;
    const SearchResult r = searchTransitions({a}, sp);
    ASSERT_FALSE(r.transitions.empty()) << jump_s << " s";
    for (const auto& c : r.transitions)
      EXPECT_GE(std::abs(static_cast<int>(c.from_frame) - static_cast<int>(c.to_frame)), jump_s * 30 - 1e-9)
          << c.from_frame << " -> " << c.to_frame;
  }
  // The clip's own frame rate turns the seconds into frames.
  auto slow = a;
  slow.fps = 15;
  SearchParams sp;
  const SearchResult r = searchTransitions({slow}, sp);
  for (const auto& c : r.transitions)
    EXPECT_GE(std::abs(static_cast<int>(c.from_frame) - static_cast<int>(c.to_frame)), 15);
  sp.min_jump_s = -1;
  EXPECT_THROW(searchTransitions({a}, sp), Error);
}

// The pruning by lower bound changes costs only where they are above threshold, never the
// transitionable frames or the transitions; the thread count changes nothing at all.
TEST(LinkSearch, PruningAndThreadsDoNotChangeTheResult) {
  std::vector<ClipSkeletons> clips;
  const Motion motions[] = {Motion::kIdle, Motion::kWalk, Motion::kCrouch};
  for (int c = 0; c < 3; ++c) {
    StickParams p;
    p.motion = motions[c];
    p.yaw = 0.7 * c;
    p.noise = 0.003;
    p.seed = c + 1;
    clips.push_back(test::stickClip(test::motionName(motions[c]), p, 30));
  }
  SearchParams exact;
  exact.prune = false;
  const SearchResult full = searchTransitions(clips, exact);
  const SearchResult pruned = searchTransitions(clips, SearchParams{});
  EXPECT_LT(pruned.stats.exact_pairs, full.stats.exact_pairs);
  ASSERT_EQ(full.transitions.size(), pruned.transitions.size());
  for (size_t t = 0; t < full.transitions.size(); ++t) {
    EXPECT_EQ(full.transitions[t].from_frame, pruned.transitions[t].from_frame);
    EXPECT_EQ(full.transitions[t].to_frame, pruned.transitions[t].to_frame);
    EXPECT_EQ(full.transitions[t].cost, pruned.transitions[t].cost);
  }
  for (size_t k = 0; k < full.pairs.size(); ++k) {
    EXPECT_EQ(full.pairs[k].transitionable, pruned.pairs[k].transitionable);
    for (size_t c = 0; c < full.pairs[k].window.size(); ++c) {
      if (pruned.pairs[k].exact[c]) EXPECT_EQ(full.pairs[k].window[c], pruned.pairs[k].window[c]);
      else EXPECT_LE(pruned.pairs[k].window[c], full.pairs[k].window[c] + 1e-6);
    }
  }
  tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
  const SearchResult serial = searchTransitions(clips, SearchParams{});
  ASSERT_EQ(serial.transitions.size(), pruned.transitions.size());
  for (size_t k = 0; k < serial.pairs.size(); ++k) EXPECT_EQ(serial.pairs[k].window, pruned.pairs[k].window);
}

TEST(LinkSearch, WindowCostAgreesWithBruteForce) {
  StickParams p, q;
  p.motion = Motion::kWalk;
  q.motion = Motion::kIdle;
  q.yaw = 1.0;
  const auto a = test::stickClip("a", p, 12);
  const auto b = test::stickClip("b", q, 12);
  SearchParams sp;
  sp.prune = false;
  const SearchResult r = searchTransitions({a, b}, sp);
  for (const auto& [i, j] : std::vector<std::pair<int, int>>{{0, 0}, {5, 7}, {11, 3}}) {
    const double brute = bruteForceWindowCost(a, b, i, j, sp, 1 * kDeg);
    EXPECT_LE(r.pair(0, 1).windowAt(i, j), brute * (1 + 1e-3));  // refined: no worse than 1-degree steps
    EXPECT_NEAR(r.pair(0, 1).windowAt(i, j), brute, 2e-3 * brute + 1e-5);
  }
}

// The fast path against the brute force (1-degree yaw steps, every pair of the window matched
// anew, no bound) on a subset of windows, half of them under the threshold: every window under the
// threshold is exact and agrees with the brute force to within its step, and every window the
// bound decided is over the threshold for the brute force too.
TEST(LinkSearch, PrunedSearchAgreesWithBruteForceOnASubset) {
  std::vector<ClipSkeletons> clips;
  const Motion motions[] = {Motion::kIdle, Motion::kWalk, Motion::kJump};
  for (int c = 0; c < 3; ++c) {
    StickParams p;
    p.motion = motions[c];
    p.yaw = 1.1 * c;
    p.noise = 0.003;
    p.seed = c + 7;
    clips.push_back(test::stickClip(test::motionName(motions[c]), p, 24));
  }
  SearchParams sp;
  sp.threshold = 0.05;
  const SearchResult r = searchTransitions(clips, sp);
  struct W {
    int a, b, i, j;
  };
  std::vector<W> under, over;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) {
      const PairResult& p = r.pair(a, b);
      for (int i = 0; i < p.rows; ++i)
        for (int j = 0; j < p.cols; ++j) {
          if (p.excluded(i, j) || !std::isfinite(p.windowAt(i, j))) continue;
          (p.windowAt(i, j) <= sp.threshold ? under : over).push_back({a, b, i, j});
        }
    }
  ASSERT_GT(under.size(), 20u);
  ASSERT_GT(over.size(), 20u);
  int decided_by_bound = 0;
  for (const auto* set : {&under, &over})
    for (size_t k = 0; k < 12; ++k) {
      const W& w = (*set)[k * 7919 % set->size()];
      const PairResult& p = r.pair(w.a, w.b);
      const size_t c = static_cast<size_t>(w.i) * p.cols + w.j;
      const double fast = p.window[c], brute = bruteForceWindowCost(clips[w.a], clips[w.b], w.i, w.j, sp, kDeg);
      if (p.exact[c]) {
        EXPECT_LE(fast, brute * (1 + 1e-3) + 1e-6) << w.a << "->" << w.b << " " << w.i << "," << w.j;
        EXPECT_NEAR(fast, brute, 3e-3 * brute + 1e-5) << w.a << "->" << w.b << " " << w.i << "," << w.j;
      } else {
        ++decided_by_bound;
        EXPECT_GT(fast, sp.threshold);
        EXPECT_LE(fast, brute + 1e-6);  // a lower bound of the exact cost
        EXPECT_GT(brute, sp.threshold) << w.a << "->" << w.b << " " << w.i << "," << w.j;
      }
      if (fast <= sp.threshold) {
        EXPECT_TRUE(p.exact[c]);
      }
    }
  EXPECT_GT(decided_by_bound, 0) << "the subset should include windows the bound decided";
}

TEST(LinkSearch, BadParametersAreRejected) {
  SearchParams sp;
  sp.threshold = -1;
  EXPECT_THROW(searchTransitions({}, sp), Error);
  sp.threshold = 0.07;
  sp.window = -2;
  EXPECT_THROW(searchTransitions({}, sp), Error);
}

}  // namespace
}  // namespace mugen::link
