#include "preprocess/link/graph_build.h"

#include <gtest/gtest.h>

#include "core/error.h"

namespace mugen::link {
namespace {

Transition cut(int from, uint32_t ff, int to, uint32_t tf, uint32_t length = 0) {
  Transition t;
  t.from_clip = from;
  t.from_frame = ff;
  t.to_clip = to;
  t.to_frame = tf;
  t.length = length;
  if (length) t.clip_file = "t.clip";
  return t;
}

MotionGraph threeClips() {
  MotionGraph g;
  for (const char* n : {"a", "b", "c"}) g.clips.push_back(GraphClip{n, std::string(n) + ".clip", 10, 30});
  g.transitions = {cut(0, 5, 1, 2), cut(1, 8, 0, 1), cut(1, 4, 2, 3)};  // c is a dead end
  return g;
}

TEST(LinkGraph, PrunesToTheLargestStronglyConnectedFrames) {
  MotionGraph g = threeClips();
  const SccSummary s = pruneToLargestScc(g);
  EXPECT_EQ(s.frames_total, 30u);
  EXPECT_EQ(s.frames_kept, 5u + 7u);  // a1..a5 and b2..b8
  ASSERT_EQ(g.clips.size(), 2u);
  EXPECT_EQ(g.clips[0].name, "a");
  EXPECT_EQ(g.clips[1].name, "b");
  EXPECT_EQ(s.dropped_clips, std::vector<std::string>{"c"});
  ASSERT_EQ(g.transitions.size(), 2u);
  EXPECT_EQ(s.transition_map, (std::vector<int>{0, 1, -1}));
  int count = 0;
  const auto comp = frameComponents(g, &count);
  EXPECT_EQ(comp[0][1], comp[1][2]);
  EXPECT_EQ(comp[0][5], comp[1][8]);
  EXPECT_NE(comp[0][0], comp[0][1]);  // the head before the first way in
  EXPECT_NE(comp[0][6], comp[0][5]);  // the tail after the last way out
}

TEST(LinkGraph, TransitionsIntoADeadTailAreDropped) {
  MotionGraph g = threeClips();
  g.transitions.push_back(cut(0, 3, 1, 9));  // b9 runs off the end of b
  const SccSummary s = pruneToLargestScc(g);
  EXPECT_EQ(s.transitions_dropped, 2u);
  for (const auto& t : g.transitions) EXPECT_FALSE(t.to_clip == 1 && t.to_frame == 9);
}

TEST(LinkGraph, KeepsTheLargerOfTwoSeparateLoops) {
  MotionGraph g;
  for (const char* n : {"a", "b", "c", "d"}) g.clips.push_back(GraphClip{n, "", 20, 30});
  g.transitions = {cut(0, 3, 1, 0), cut(1, 4, 0, 0),     // a0..a3 + b0..b4: 9 frames
                   cut(2, 15, 3, 0), cut(3, 10, 2, 0)};  // c0..c15 + d0..d10: 27 frames
  const SccSummary s = pruneToLargestScc(g);
  EXPECT_EQ(s.frames_kept, 27u);
  ASSERT_EQ(g.clips.size(), 2u);
  EXPECT_EQ(g.clips[0].name, "c");
  EXPECT_EQ(g.transitions[0].from_clip, 0);
  EXPECT_EQ(g.transitions[0].to_clip, 1);
}

TEST(LinkGraph, WaitTableCountsFramesThroughOtherClips) {
  MotionGraph g = threeClips();
  g.transitions[0].length = 3;  // a5 -> (3 transition frames) -> b2
  g.transitions[0].clip_file = "a_b.clip";
  computeWaits(g);
  ASSERT_EQ(g.wait.size(), 3u);
  EXPECT_EQ(g.wait[0][0][0], 0);
  EXPECT_EQ(g.wait[0][0][1], 5 + 4);      // five frames to a5, three transition frames, then b2
  EXPECT_EQ(g.wait[0][5][1], 4);
  EXPECT_EQ(g.wait[0][6][1], -1);         // past a's last way out
  EXPECT_EQ(g.wait[1][0][0], 8 + 1);
  EXPECT_EQ(g.wait[1][0][2], 4 + 1);
  EXPECT_EQ(g.wait[0][0][2], 5 + 4 + 2 + 1);  // through b: a5 -> b2, b2 -> b4, b4 -> c3
  EXPECT_EQ(g.wait[2][0][0], -1);
  EXPECT_EQ(g.wait[2][9][2], 0);
}

TEST(LinkGraph, LoopsAndAssembly) {
  TransitionCandidate c;
  c.from_clip = 0;
  c.from_frame = 8;
  c.to_clip = 0;
  c.to_frame = 2;
  c.cost = 0.01;
  c.match.matched = true;
  c.match.yaw = 0.25;
  c.match.translation = Eigen::Vector3d(1, 2, 0.3);  // the height is the centroids', not the floor's
  MotionGraph g = assembleGraph({GraphClip{"a", "a.clip", 10, 30}}, {c});
  ASSERT_EQ(g.transitions.size(), 1u);
  EXPECT_EQ(g.transitions[0].yaw, 0.25);
  EXPECT_EQ(g.transitions[0].translation, Eigen::Vector3d(1, 2, 0));
  EXPECT_TRUE(g.transitions[0].clip_file.empty());
  findLoops(g);
  ASSERT_EQ(g.loops.size(), 1u);
  EXPECT_EQ(g.loops[0].transition, 0);
  computeWaits(g);
  g.validate("test graph");
  c.to_frame = 10;
  EXPECT_THROW(assembleGraph({GraphClip{"a", "a.clip", 10, 30}}, {c}), Error);
}

}  // namespace
}  // namespace mugen::link

namespace mugen::link {
namespace {

TransitionCandidate candidate(int from, uint32_t ff, int to, uint32_t tf, double cost) {
  TransitionCandidate c;
  c.from_clip = from;
  c.from_frame = ff;
  c.to_clip = to;
  c.to_frame = tf;
  c.cost = cost;
  return c;
}

TEST(LinkGraph, SelectionKeepsTheCheapestSpacedTransitionsPerClipPair) {
  // Pair (0->1): frames 10 (0.02), 12 (0.01), 30 (0.03), 31 (0.015), 45 (0.05). With 3 per pair
  // and 10 frames apart: 12 first, then 31, then 10 is too close to 12, 30 too close to 31,
  // so 45. Pair (1->0) has one candidate and keeps it; (0->0) keeps its two, being far apart.
  const std::vector<TransitionCandidate> all = {
      candidate(0, 10, 1, 3, 0.02), candidate(0, 12, 1, 4, 0.01), candidate(0, 30, 1, 9, 0.03),
      candidate(0, 31, 1, 8, 0.015), candidate(0, 45, 1, 1, 0.05), candidate(1, 7, 0, 2, 0.04),
      candidate(0, 40, 0, 2, 0.04), candidate(0, 2, 0, 40, 0.04)};
  const auto kept = selectTransitions(all, TransitionSelection{3, 10});
  std::vector<std::pair<int, uint32_t>> got;
  for (const auto& c : kept) got.push_back({c.from_clip * 100 + c.to_clip, c.from_frame});
  EXPECT_EQ(got, (std::vector<std::pair<int, uint32_t>>{{1, 12}, {1, 31}, {1, 45}, {100, 7}, {0, 40}, {0, 2}}));

  // Two per pair: 45 goes.
  EXPECT_EQ(selectTransitions(all, TransitionSelection{2, 10}).size(), 5u);
  // Zero per pair keeps every candidate, in order.
  const auto every = selectTransitions(all, TransitionSelection{0, 10});
  ASSERT_EQ(every.size(), all.size());
  for (size_t i = 0; i < all.size(); ++i) EXPECT_EQ(every[i].from_frame, all[i].from_frame);
  EXPECT_THROW(selectTransitions(all, TransitionSelection{-1, 10}), Error);
}

}  // namespace
}  // namespace mugen::link

namespace mugen::link {
namespace {

// Two 60-frame clips joined once each way near their ends: a request early in a clip waits for
// most of it. Exits are added until no frame of the loop waits longer than allowed for the other
// clip, each the one that shortens the longest wait most (the cheaper of equals), and no more.
TEST(LinkGraph, ExitsAreAddedUntilEveryWaitIsShortEnough) {
  std::vector<GraphClip> clips;
  for (const char* n : {"a", "b"}) clips.push_back(GraphClip{n, "", 60, 30});
  std::vector<TransitionCandidate> cands = {candidate(0, 55, 1, 5, 0.01), candidate(1, 55, 0, 5, 0.01)};
  for (uint32_t f = 8; f < 55; f += 4) {
    cands.push_back(candidate(0, f, 1, f, 0.03));
    cands.push_back(candidate(0, f, 1, f + 1, 0.02));  // cheaper: taken among equals
    cands.push_back(candidate(1, f, 0, f, 0.025));
  }
  const std::vector<uint32_t> lengths(cands.size(), 5);
  std::vector<char> keep(cands.size(), 0);
  keep[0] = keep[1] = 1;
  const ExitDensityResult r = densifyExits(clips, cands, lengths, 0.5, &keep);  // 15 frames
  EXPECT_EQ(r.waits_over, 0u);
  EXPECT_LE(r.worst_wait_frames, 15);
  EXPECT_GT(r.added, 0u);
  std::vector<TransitionCandidate> kept;
  for (size_t i = 0; i < cands.size(); ++i)
    if (keep[i]) kept.push_back(cands[i]);
  EXPECT_LT(kept.size(), cands.size() * 2 / 3) << "added more than the waits need";
  for (const auto& k : kept) EXPECT_NE(k.cost, 0.03) << k.from_clip << " " << k.from_frame << " -> " << k.to_frame;
  MotionGraph g = assembleGraph(clips, kept);
  for (auto& t : g.transitions) t.length = 5;
  pruneToLargestScc(g);
  computeWaits(g);
  const WaitSummary ws = summariseWaits(g);
  EXPECT_LE(ws.worst_frames, 15);
  EXPECT_EQ(ws.worst_frames, r.worst_wait_frames);
  // Off, nothing is added; a wait no candidate shortens is left as it is.
  std::vector<char> base(cands.size(), 0);
  base[0] = base[1] = 1;
  const std::vector<TransitionCandidate> two = {cands[0], cands[1]};
  std::vector<char> only(2, 1);
  const ExitDensityResult none = densifyExits(clips, two, {5, 5}, 0.5, &only);
  EXPECT_EQ(none.added, 0u);
  EXPECT_GT(none.waits_over, 0u);
  EXPECT_THROW(densifyExits(clips, cands, lengths, -1, &base), Error);
}

}  // namespace
}  // namespace mugen::link
