#include "core/graph.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/fileio.h"
#include "tests/core/core_fixtures.h"
#include "tests/support/test_support.h"

namespace mugen {
namespace {

using test::expectError;

// Two clips (walk 4 frames, wave 3), a loop in walk, a transition each way, and the wait table.
MotionGraph makeGraph() {
  MotionGraph g;
  g.clips = {{"walk", "clips/walk.clip", 4, 30}, {"wave", "clips/wave.clip", 3, 29.97}};
  Transition loop;
  loop.from_clip = 0, loop.from_frame = 3, loop.to_clip = 0, loop.to_frame = 0;
  loop.cost = 0.0125;
  loop.clip_file = "transitions/walk_3_walk_0.clip";
  loop.length = 5;
  Transition to_wave;
  to_wave.from_clip = 0, to_wave.from_frame = 1, to_wave.to_clip = 1, to_wave.to_frame = 0;
  to_wave.cost = 0.031;
  to_wave.translation = {0.25, -0.125, 0.001};
  to_wave.yaw = -0.7;
  to_wave.clip_file = "transitions/walk_1_wave_0.clip";
  to_wave.length = 8;
  Transition cut;  // a cut: no transition clip
  cut.from_clip = 1, cut.from_frame = 2, cut.to_clip = 0, cut.to_frame = 2;
  cut.cost = 0;
  g.transitions = {loop, to_wave, cut};
  g.loops = {{0, 0}};
  g.wait = {{{0, 8}, {0, 11}, {0, 14}, {0, 11}},  // walk: frames 0..3, wait for walk, wave
            {{2, 0}, {1, 0}, {0, 0}}};
  return g;
}

TEST(Graph, SaveLoadRoundTrip) {
  test::TempDir dir;
  const MotionGraph g = makeGraph();
  g.save(dir.str("graph.json"));
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path()), {}), 1);
  const MotionGraph h = MotionGraph::load(dir.str("graph.json"));
  ASSERT_EQ(h.clips.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(h.clips[i].name, g.clips[i].name);
    EXPECT_EQ(h.clips[i].file, g.clips[i].file);
    EXPECT_EQ(h.clips[i].frames, g.clips[i].frames);
    EXPECT_EQ(h.clips[i].fps, g.clips[i].fps);
  }
  ASSERT_EQ(h.transitions.size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    const Transition &a = g.transitions[i], &b = h.transitions[i];
    EXPECT_EQ(a.from_clip, b.from_clip);
    EXPECT_EQ(a.from_frame, b.from_frame);
    EXPECT_EQ(a.to_clip, b.to_clip);
    EXPECT_EQ(a.to_frame, b.to_frame);
    EXPECT_EQ(a.cost, b.cost);
    EXPECT_EQ(a.translation, b.translation);
    EXPECT_EQ(a.yaw, b.yaw);
    EXPECT_EQ(a.clip_file, b.clip_file);
    EXPECT_EQ(a.length, b.length);
  }
  ASSERT_EQ(h.loops.size(), 1u);
  EXPECT_EQ(h.loops[0].clip, 0);
  EXPECT_EQ(h.loops[0].transition, 0);
  EXPECT_TRUE(h.wait.empty());  // not stored: the player computes its own
  EXPECT_EQ(h.clipIndex("wave"), 1);
  EXPECT_EQ(h.clipIndex("jump"), -1);

  // Clips are referred to by name in the file, so it reads without counting array positions.
  const auto j = readJsonFile(dir.str("graph.json"));
  EXPECT_EQ(j["format"], "mugen-graph");
  EXPECT_EQ(j["transitions"][1]["to_clip"], "wave");
  EXPECT_FALSE(j.contains("wait"));
}

// Graphs linked before the wait table was dropped from graph.json still read, table and all.
TEST(Graph, OlderFilesWithAWaitTableRead) {
  test::TempDir dir;
  const MotionGraph g = makeGraph();
  g.save(dir.str("graph.json"));
  nlohmann::json j = readJsonFile(dir.str("graph.json"));
  j["wait"] = g.wait;
  test::writeText(dir.str("graph.json"), j.dump());
  EXPECT_EQ(MotionGraph::load(dir.str("graph.json")).wait, g.wait);
}

// p_source = R_z(yaw) p_target + translation, turning about +Z counter-clockwise seen from above.
TEST(Graph, SourceFromTargetTurnsAboutZThenTranslates) {
  Transition t;
  t.yaw = std::numbers::pi / 2;
  t.translation = {1.0, 2.0, 0.5};
  const Eigen::Vector3d p = t.sourceFromTarget() * Eigen::Vector3d(1.0, 0.0, 3.0);
  EXPECT_NEAR((p - Eigen::Vector3d(1.0, 3.0, 3.5)).norm(), 0, 1e-12);
  const Eigen::Isometry3d m = sourceFromTarget(-0.7, Eigen::Vector3d::Zero());
  const Eigen::Vector3d q(0.3, -1.1, 2.0), r = m * q;
  EXPECT_DOUBLE_EQ(r.x(), std::cos(-0.7) * q.x() - std::sin(-0.7) * q.y());
  EXPECT_DOUBLE_EQ(r.y(), std::sin(-0.7) * q.x() + std::cos(-0.7) * q.y());
  EXPECT_DOUBLE_EQ(r.z(), q.z());
}

TEST(Graph, OptionalPartsMayBeAbsent) {
  test::TempDir dir;
  test::writeText(dir.str("g.json"),
                  R"({"format":"mugen-graph","version":1,
                      "clips":[{"name":"a","file":"a.clip","frames":10,"fps":30}]})");
  const MotionGraph g = MotionGraph::load(dir.str("g.json"));
  EXPECT_EQ(g.clips.size(), 1u);
  EXPECT_TRUE(g.transitions.empty());
  EXPECT_TRUE(g.loops.empty());
  EXPECT_TRUE(g.wait.empty());
}

TEST(Graph, ValidateNamesFieldAndReason) {
  auto bad = [](auto mutate, std::initializer_list<std::string> needles) {
    MotionGraph g = makeGraph();
    mutate(g);
    expectError([&] { g.validate("graph.json"); }, needles);
  };
  bad([](MotionGraph& g) { g.transitions[1].to_frame = 3; },
      {"graph.json field transitions[1].to_frame", "past the end of clip 'wave'", "3 frames"});
  bad([](MotionGraph& g) { g.transitions[2].from_clip = 5; },
      {"transitions[2].from_clip", "out of range"});
  bad([](MotionGraph& g) { g.transitions[0].cost = NAN; }, {"transitions[0].cost"});
  bad([](MotionGraph& g) { g.transitions[0].translation.y() = INFINITY; },
      {"transitions[0].translation", "not finite"});
  bad([](MotionGraph& g) { g.transitions[0].length = 0; }, {"transitions[0].length"});
  bad([](MotionGraph& g) { g.transitions[2].length = 4; }, {"transitions[2].length", "cut"});
  bad([](MotionGraph& g) { g.clips[1].name = "walk"; }, {"clips[1].name", "used twice"});
  bad([](MotionGraph& g) { g.clips[0].fps = 0; }, {"clips[0].fps", "not positive"});
  bad([](MotionGraph& g) { g.clips[0].frames = 0; }, {"clips[0].frames"});
  bad([](MotionGraph& g) { g.loops[0].transition = 1; },
      {"loops[0].transition", "does not lead from clip 'walk' back into it"});
  bad([](MotionGraph& g) { g.loops[0].transition = 9; }, {"loops[0].transition", "out of range"});
  bad([](MotionGraph& g) { g.wait[1].pop_back(); }, {"field wait[1]", "2 frames", "has 3"});
  bad([](MotionGraph& g) { g.wait[0][2].push_back(0); }, {"wait[0][2]", "3 entries for 2 clips"});
  bad([](MotionGraph& g) { g.wait[0][1][0] = 4; }, {"wait[0][1][0]", "must be 0"});
  bad([](MotionGraph& g) { g.wait[0][1][1] = -2; }, {"wait[0][1][1]", "below -1"});
}

TEST(Graph, BadFilesNameFieldAndReason) {
  test::TempDir dir;
  const std::string p = dir.str("graph.json");
  makeGraph().save(p);
  nlohmann::json good = readJsonFile(p);
  good["wait"] = makeGraph().wait;  // as older files stored it
  auto bad = [&](auto mutate, std::initializer_list<std::string> needles) {
    nlohmann::json j = good;
    mutate(j);
    test::writeText(p, j.dump());
    expectError([&] { MotionGraph::load(p); }, needles);
  };
  using nlohmann::json;
  bad([](json& j) { j["version"] = 2; }, {p + " field version", "newer"});
  bad([](json& j) { j["format"] = "mugen-rig"; }, {p + " field format", "not 'mugen-graph'"});
  bad([](json& j) { j.erase("clips"); }, {p, "missing field 'clips'"});
  bad([](json& j) { j["transitions"][1]["to_clip"] = "jump"; },
      {p + " field transitions[1].to_clip", "'jump'"});
  bad([](json& j) { j["transitions"][0]["from_frame"] = -1; },
      {"transitions[0].from_frame", "outside"});
  bad([](json& j) { j["transitions"][0]["from_frame"] = 4; },
      {"transitions[0].from_frame", "past the end of clip 'walk'"});
  bad([](json& j) { j["transitions"][0]["translation"] = {1, 2}; },
      {"transitions[0].translation", "3 numbers"});
  bad([](json& j) { j["transitions"][2].erase("cost"); }, {"transitions[2]", "missing field 'cost'"});
  bad([](json& j) { j["clips"][0]["frames"] = "four"; }, {"clips[0].frames", "not an integer"});
  bad([](json& j) { j["clips"][1]["fps"] = nullptr; }, {"clips[1].fps", "not a number"});
  bad([](json& j) { j["loops"][0]["clip"] = "wave"; }, {"loops[0].transition"});
  bad([](json& j) { j["wait"][0][0][1] = 1.5; }, {"wait[0][0][1]", "integer"});
  bad([](json& j) { j["wait"][1] = 7; }, {"wait[1]", "not an array"});
  bad([](json& j) { j["clips"] = json::object(); }, {"field clips", "not an array"});
  expectError([&] { MotionGraph::load(dir.str("none.json")); }, {"none.json", "cannot open"});
}

TEST(Graph, EveryTruncationAndByteCorruptionIsAnError) {
  test::TempDir dir;
  const std::string good = dir.str("good.json"), p = dir.str("graph.json");
  makeGraph().save(good);
  const std::string text = test::fileText(good);
  // The file ends in "}\n": every cut before the closing brace breaks the JSON.
  for (size_t n = 0; n + 1 < text.size(); ++n) {
    test::writeText(p, text.substr(0, n));
    SCOPED_TRACE("truncated to " + std::to_string(n));
    expectError([&] { MotionGraph::load(p); }, {p, "offset"});
  }
  EXPECT_GT(test::corruptEveryByte(text, p, 0x21, [&] { MotionGraph::load(p); }), int(text.size() / 2));
}

}  // namespace
}  // namespace mugen
