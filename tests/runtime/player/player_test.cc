#include "runtime/player/player.h"

#include <gtest/gtest.h>

#include <set>

#include "core/error.h"
#include "runtime/player/content_clock.h"
#include "runtime/player/experience.h"
#include "runtime/player/wait_survey.h"

namespace mugen::runtime {
namespace {

Transition edge(int from, uint32_t ff, int to, uint32_t tf, uint32_t len, double cost = 0.01) {
  Transition t;
  t.from_clip = from;
  t.from_frame = ff;
  t.to_clip = to;
  t.to_frame = tf;
  t.length = len;
  t.cost = cost;
  return t;
}

// Three 50-frame clips, each with a self loop, and a ring of transitions between them.
MotionGraph threeClips() {
  MotionGraph g;
  for (const char* n : {"idle", "walk", "wave"}) {
    GraphClip c;
    c.name = n;
    c.file = std::string(n) + ".clip";
    c.frames = 50;
    g.clips.push_back(c);
  }
  g.transitions = {edge(0, 45, 0, 3, 6),  edge(1, 44, 1, 2, 6),  edge(2, 47, 2, 1, 6),
                   edge(0, 20, 1, 10, 8), edge(1, 30, 2, 5, 8),  edge(2, 25, 0, 12, 8),
                   edge(0, 33, 2, 40, 4), edge(2, 10, 1, 15, 10)};
  g.loops = {{0, 0}, {1, 1}, {2, 2}};
  return g;
}

bool isPlayable(const Player& p) {
  const ContentFrame& f = p.current();
  if (f.transition >= 0) return f.frame < p.graph().transitions[f.transition].length;
  return f.clip >= 0 && f.frame < p.graph().clips[f.clip].frames &&
         p.paths().alive[f.clip][f.frame];
}

TEST(GraphPaths, WaitsFollowTheDefinition) {
  const MotionGraph g = threeClips();
  const GraphPaths paths = computeGraphPaths(g);
  // Frame 20 of idle: its transition to walk costs its 8 in-between frames plus one step.
  EXPECT_EQ(paths.wait[0][20][1], 9);
  // Frame 19 of idle: one step on, then the same transition.
  EXPECT_EQ(paths.wait[0][19][1], 10);
  EXPECT_EQ(paths.wait[1][7][1], 0);
  // Frames after the self loop and every outgoing transition cannot go on forever.
  EXPECT_FALSE(paths.alive[0][46]);
  EXPECT_TRUE(paths.alive[0][45]);
  EXPECT_EQ(paths.wait[0][46][1], -1);
}

TEST(Player, RandomModeVisitsEveryClipAndNeverStops) {
  PlayerOptions opt;
  opt.mode = PlayMode::kRandom;
  opt.seed = 7;
  Player p(threeClips(), opt);
  std::set<int> clips;
  size_t transitions = 0;
  for (int i = 0; i < 10000; ++i) {
    p.advance();
    ASSERT_TRUE(isPlayable(p)) << "step " << i;
    if (p.current().clip >= 0) clips.insert(p.current().clip);
    for (const PlayerEvent& e : p.takeEvents()) transitions += e.kind == PlayerEvent::Kind::kTransition;
  }
  EXPECT_EQ(clips.size(), 3u);
  EXPECT_GT(transitions, 50u);
}

TEST(Player, RandomModeIsDeterministicForASeed) {
  PlayerOptions opt;
  opt.seed = 3;
  Player a(threeClips(), opt), b(threeClips(), opt);
  for (int i = 0; i < 2000; ++i) {
    a.advance();
    b.advance();
    ASSERT_EQ(a.current().clip, b.current().clip);
    ASSERT_EQ(a.current().frame, b.current().frame);
  }
}

TEST(Player, RandomModeHonoursWeights) {
  PlayerOptions opt;
  opt.weights = {{"wave", 0.0}};
  Player p(threeClips(), opt);
  for (int i = 0; i < 5000; ++i) {
    p.advance();
    ASSERT_NE(p.current().clip, 2) << "a zero-weight clip was drawn at step " << i;
  }
}

TEST(Player, LoopModeReturnsToTheLoopEntryFrame) {
  PlayerOptions opt;
  opt.mode = PlayMode::kLoop;
  opt.start_clip = "walk";
  Player p(threeClips(), opt);
  std::vector<uint64_t> returns;
  for (int i = 0; i < 500; ++i) {
    p.advance();
    ASSERT_TRUE(p.current().transition >= 0 || p.current().clip == 1);
    if (p.current().clip == 1 && p.current().frame == 2) returns.push_back(p.step());
  }
  // Walk's loop: frame 44 -> 6 in-between frames -> frame 2; a period of 44 - 2 + 6 + 1 = 49.
  ASSERT_GE(returns.size(), 5u);
  for (size_t i = 1; i < returns.size(); ++i) EXPECT_EQ(returns[i] - returns[i - 1], 49u);
}

TEST(Player, LoopModeWithoutALoopIsAnError) {
  MotionGraph g = threeClips();
  g.loops.clear();
  g.transitions.erase(g.transitions.begin());  // idle's self loop
  PlayerOptions opt;
  opt.mode = PlayMode::kLoop;
  opt.start_clip = "idle";
  try {
    Player p(g, opt);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("idle"), std::string::npos) << e.what();
  }
}

TEST(Player, InteractiveRequestTakesTheShortestWait) {
  for (uint32_t at : {0u, 5u, 19u, 20u, 21u, 40u}) {
    for (int target : {1, 2}) {
      PlayerOptions opt;
      opt.mode = PlayMode::kInteractive;
      opt.start_clip = "idle";
      Player p(threeClips(), opt);
      while (!(p.current().clip == 0 && p.current().frame == at)) p.advance();
      const int32_t expected = p.paths().wait[0][at][target];
      ASSERT_GT(expected, 0);
      EXPECT_EQ(p.request(target), expected);
      const uint64_t start = p.step();
      while (p.current().clip != target) p.advance();
      EXPECT_EQ(static_cast<int32_t>(p.step() - start), expected)
          << "request for clip " << target << " at idle frame " << at;
      bool served = false;
      for (const PlayerEvent& e : p.takeEvents())
        if (e.kind == PlayerEvent::Kind::kRequestServed) {
          served = true;
          EXPECT_EQ(e.wait, expected);
        }
      EXPECT_TRUE(served);
      // Interactive mode then stays in the requested motion.
      for (int i = 0; i < 300; ++i) {
        p.advance();
        ASSERT_TRUE(p.current().transition >= 0 || p.current().clip == target);
      }
    }
  }
}

TEST(Player, RemovedClipIsLeftAndPlaybackGoesOn) {
  PlayerOptions opt;
  opt.seed = 11;
  Player p(threeClips(), opt);
  p.removeClip(0);  // the clip being played
  EXPECT_NE(p.current().clip, 0);
  for (int i = 0; i < 3000; ++i) {
    p.advance();
    ASSERT_TRUE(isPlayable(p));
    ASSERT_NE(p.current().clip, 0);
    if (p.current().transition >= 0) {
      const Transition& t = p.graph().transitions[p.current().transition];
      ASSERT_NE(t.to_clip, 0);
      ASSERT_NE(t.from_clip, 0);
    }
  }
}

TEST(Player, AlignmentAccumulatesOverTransitions) {
  MotionGraph g = threeClips();
  for (Transition& t : g.transitions) {
    t.translation = Eigen::Vector3d(0.1, 0, 0);
    t.yaw = 0;
  }
  PlayerOptions opt;
  opt.mode = PlayMode::kLoop;
  opt.start_clip = "idle";
  Player p(g, opt);
  while (p.current().transition < 0) p.advance();
  EXPECT_NEAR(p.current().world_from_content.translation().x(), 0.0, 1e-12);
  while (p.current().transition >= 0) p.advance();
  EXPECT_NEAR(p.current().world_from_content.translation().x(), 0.1, 1e-12);
}

// Three 120-frame clips with a way out to each other clip every 10 frames, a self loop near each
// end, and 8-frame transitions: a graph that gives the director a choice at almost every frame.
MotionGraph denseClips() {
  MotionGraph g;
  for (const char* n : {"idle", "walk", "wave"}) g.clips.push_back({n, std::string(n) + ".clip", 120, 30});
  for (int c = 0; c < 3; ++c) {
    g.transitions.push_back(edge(c, 110, c, 4, 8));
    g.loops.push_back({c, static_cast<int>(g.transitions.size() - 1)});
    for (int d = 0; d < 3; ++d)
      if (d != c)
        for (uint32_t f = 5 + 3 * d; f < 115; f += 10) g.transitions.push_back(edge(c, f, d, (f * 7 + 13 * c) % 100, 8));
  }
  return g;
}

// Segments of clip frames between transitions: (clip, entry frame, frames played, exit frame).
struct Segment {
  int clip;
  uint32_t entry, frames, exit;
};

TEST(Player, RandomModePlaysAtLeastTheMinimumSegment) {
  for (const MotionGraph& g : {threeClips(), denseClips()}) {
    PlayerOptions opt;
    opt.seed = 9;
    opt.min_segment_s = 1.5;  // 45 frames
    Player p(g, opt);
    const auto out = transitionsByFrame(g);
    std::vector<Segment> segments{{p.current().clip, p.current().frame, 1, p.current().frame}};
    int last_transition = -1;
    for (int i = 0; i < 20000; ++i) {
      p.advance();
      ASSERT_TRUE(isPlayable(p));
      for (const PlayerEvent& e : p.takeEvents())
        if (e.kind == PlayerEvent::Kind::kTransition) {
          ASSERT_NE(e.transition, last_transition) << "the same transition twice in a row at step " << e.step;
          last_transition = e.transition;
          // A self-transition goes on with the same motion: the segment continues.
          if (g.transitions[e.transition].from_clip != g.transitions[e.transition].to_clip)
            segments.push_back({g.transitions[e.transition].to_clip, g.transitions[e.transition].to_frame, 0, 0});
        }
      if (p.current().clip >= 0) {
        ++segments.back().frames;
        segments.back().exit = p.current().frame;
      }
    }
    segments.pop_back();  // still playing
    ASSERT_GT(segments.size(), 20u);
    for (const Segment& s : segments) {
      // Shorter only when it left by the clip's last way out to another clip.
      uint32_t last_exit = 0;
      for (const Transition& t : g.transitions)
        if (t.from_clip == s.clip && t.to_clip != s.clip) last_exit = std::max(last_exit, t.from_frame);
      if (s.frames < 45) {
        EXPECT_EQ(s.exit, last_exit) << g.clips[s.clip].name << " entered at " << s.entry << ", " << s.frames
                                     << " frames";
      }
    }
  }
}

TEST(Player, RandomModeShowsEveryClipNearlyWholeAndMostlyCaptured) {
  PlayerOptions opt;
  opt.seed = 4;
  const MotionGraph g = denseClips();
  Player p(g, opt);
  Experience x(g);
  x.add(p.current(), nullptr);
  for (int i = 0; i < 30 * 600; ++i) x.add(p.advance(), nullptr);  // 10 minutes
  const nlohmann::json r = x.report();
  EXPECT_GE(r["captured_share"].get<double>(), 0.8);
  EXPECT_GE(r["captured_stretches"]["mean_s"].get<double>(), 1.5);
  // Frames before a clip's first entry and after its last way out can never be shown.
  for (const auto& [clip, share] : r["clip_frames_shown_share"].items()) EXPECT_GE(share.get<double>(), 0.85) << clip;
}

TEST(Player, BadDirectorSettingsNameTheField) {
  PlayerOptions opt;
  opt.min_segment_s = -1;
  try {
    Player p(threeClips(), opt);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.where(), "player.min_segment_s");
  }
  opt.min_segment_s = 1.5;
  opt.weights = {{"idle", 1.0}, {"dance", 2.0}};
  try {
    Player p(threeClips(), opt);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.where(), "player.weights.dance");
    EXPECT_NE(e.why().find("dance"), std::string::npos);
  }
}

TEST(Experience, CountsCapturedFramesStretchesAndTurns) {
  MotionGraph g = threeClips();
  g.transitions[3].yaw = M_PI / 2;  // idle 20 -> walk 10 turns a quarter
  PlayerOptions opt;
  opt.mode = PlayMode::kInteractive;
  opt.start_clip = "idle";
  Player p(g, opt);
  Experience x(g);
  x.add(p.current(), nullptr);
  ASSERT_EQ(p.current().frame, 0u);
  p.request(1);  // idle 0..20, 8 in-betweens, then walk from 10
  for (int i = 0; i < 40; ++i) x.add(p.advance(), nullptr);
  const nlohmann::json r = x.report();
  EXPECT_EQ(r["content_frames"], 41);
  EXPECT_EQ(r["transitions"], 1);
  EXPECT_NEAR(r["captured_share"].get<double>(), 33.0 / 41, 1e-9);  // 21 idle + 12 walk frames
  EXPECT_EQ(r["captured_stretches"]["completed"], 1);
  EXPECT_NEAR(r["captured_stretches"]["shortest_s"].get<double>(), 21 / 30.0, 1e-9);
  EXPECT_NEAR(r["largest_turn_deg"].get<double>(), 90.0, 1e-6);
  EXPECT_NEAR(r["clip_frames_shown_share"]["walk"].get<double>(), 12 / 50.0, 1e-9);
}

TEST(Experience, PopComparesTransitionSpeedWithTheClips) {
  // Points moving 1 cm a frame in clips and 3 cm a frame into the transition: pop figure 3.
  MotionGraph g = threeClips();
  Experience x(g);
  auto skeleton = [](float x0) {
    Skeleton s;
    s.parts.push_back({{Eigen::Vector3f(x0, 0, 1), Eigen::Vector3f(x0, 0, 1.5f)}, -1, -1, ""});
    return s;
  };
  float pos = 0;
  ContentFrame f;
  f.clip = 0;
  for (uint32_t k = 0; k < 10; ++k, pos += 0.01f) {
    f.frame = k;
    const Skeleton s = skeleton(pos);
    x.add(f, &s);
  }
  f.clip = -1;
  f.transition = 3;
  f.frame = 0;
  pos += 0.02f;
  const Skeleton s = skeleton(pos);
  x.add(f, &s);
  const nlohmann::json r = x.report();
  EXPECT_NEAR(r["pop"]["clip_speed_p99_mps"].get<double>(), 0.3, 1e-4);
  EXPECT_NEAR(r["pop"]["figure"].get<double>(), 3.0, 1e-3);
}

TEST(WaitSurvey, MeasuredWaitsEqualThePredictionsAtRandomMoments) {
  PlayerOptions opt;
  opt.mode = PlayMode::kInteractive;
  WaitSurveyOptions so;
  so.requests = 100;
  so.seed = 3;
  const MotionGraph g = denseClips();
  const WaitSurvey s = surveyRequestWaits(g, opt, so);
  EXPECT_EQ(s.waits_s.size(), 100u);
  EXPECT_EQ(s.mismatches, 0u);
  // Ways out to each clip every 10 frames and 8 in-betweens: well under a second.
  EXPECT_LE(s.worst_s, 1.0);
  EXPECT_GT(s.median_s, 0);
}

TEST(ContentClock, ThirtyOnNinetyHasNoDrift) {
  ContentClock clock(30, 90);
  uint64_t total = 0;
  for (uint64_t i = 0; i < 90ull * 3600 * 24; ++i) {  // one day of display frames
    const auto t = clock.tick();
    total += t.advance;
    if (i % 3 == 0) {
      ASSERT_EQ(t.alpha, 0.0);
    }
  }
  EXPECT_EQ(total, 30ull * 3600 * 24 - 1);  // the first tick shows content frame 0
}

TEST(ContentClock, BlendFactorRises) {
  ContentClock clock(30, 90);
  const auto a = clock.tick(), b = clock.tick(), c = clock.tick(), d = clock.tick();
  EXPECT_DOUBLE_EQ(a.alpha, 0.0);
  EXPECT_NEAR(b.alpha, 1.0 / 3, 1e-12);
  EXPECT_NEAR(c.alpha, 2.0 / 3, 1e-12);
  EXPECT_EQ(d.advance, 1u);
  EXPECT_DOUBLE_EQ(d.alpha, 0.0);
}

}  // namespace
}  // namespace mugen::runtime
