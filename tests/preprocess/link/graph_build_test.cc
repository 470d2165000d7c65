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
  c.match.translation = Eigen::Vector3d(1, 2, 0);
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
