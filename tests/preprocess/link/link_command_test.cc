#include "preprocess/link/link_command.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/clip.h"
#include "core/error.h"
#include "core/fileio.h"
#include "core/graph.h"
#include "tests/preprocess/link/stick_figure.h"
#include "tests/support/test_support.h"

namespace mugen::link {
namespace {

using test::Motion;
using test::StickParams;

void writeClip(const std::string& path, const ClipSkeletons& c) {
  ClipWriter w(path, c.name, 30);
  for (size_t f = 0; f < c.frames.size(); ++f) {
    ClipFrame fr;
    fr.skeleton = c.frames[f];
    fr.timestamp = f / 30.0;
    fr.source_frame = static_cast<uint32_t>(f);
    w.append(fr);
  }
  w.finish();
}

std::string program() { return test::binDir() + "/preprocess/mugen-preprocess"; }

class LinkCommand : public ::testing::Test {
 protected:
  void SetUp() override {
    StickParams idle, crouch;
    idle.motion = Motion::kIdle;
    crouch.motion = Motion::kCrouch;
    crouch.yaw = 1.2;
    crouch.position = Eigen::Vector3d(1, 0.5, 0);
    writeClip(dir.str("idle.clip"), test::stickClip("idle", idle, 30));
    writeClip(dir.str("crouch.clip"), test::stickClip("crouch", crouch, 30));
  }
  test::TempDir dir;
};

TEST_F(LinkCommand, WritesGraphTableHeatmapsAndReport) {
  std::string out;
  const std::string cmd = program() + " link " + dir.str("idle.clip") + " " + dir.str("crouch.clip") + " --out " +
                          dir.str("graph") + " --report " + dir.str("report.json");
  ASSERT_EQ(test::runCommand(cmd, &out), 0) << out;
  const MotionGraph g = MotionGraph::load(dir.str("graph/graph.json"));
  ASSERT_EQ(g.clips.size(), 2u);
  EXPECT_EQ(g.clips[0].file, "../idle.clip");
  EXPECT_FALSE(g.transitions.empty());
  EXPECT_FALSE(readJsonFile(dir.str("graph/graph.json")).contains("wait"));  // the player computes it
  for (const Transition& t : g.transitions) {
    EXPECT_LE(t.cost, SearchParams{}.threshold);
    // Each edge has its transition clip (skeletons only here: these clips have no meshes).
    ASSERT_FALSE(t.clip_file.empty());
    // Its length follows how far apart the poses are, within the default bounds.
    EXPECT_GE(t.length, 4u);
    EXPECT_LE(t.length, 16u);
    EXPECT_EQ(ClipReader(dir.str("graph/" + t.clip_file)).frameCount(), t.length);
    // crouch was recorded turned by 1.2 rad: joining it to idle turns it back.
    if (t.from_clip == 0 && t.to_clip == 1) {  // different poses
      EXPECT_NEAR(std::remainder(t.yaw + 1.2, 2 * M_PI), 0, 0.1);
    }
  }
  const auto table = readJsonFile(dir.str("graph/transitionable.json"));
  EXPECT_EQ(table["ordered_pairs"], 2);
  EXPECT_EQ(table["pairs"][0]["frames"], 30);
  EXPECT_TRUE(std::filesystem::exists(dir.str("graph/transitionable.md")));
  for (const char* h : {"00_idle__00_idle", "00_idle__01_crouch", "01_crouch__00_idle", "01_crouch__01_crouch"}) {
    const auto png = readFileBytes(dir.str(std::string("graph/heatmaps/") + h + ".png"));
    ASSERT_GT(png.size(), 8u);
    EXPECT_EQ(png[1], 'P');
  }
  const auto report = readJsonFile(dir.str("report.json"));
  EXPECT_EQ(report["command"], "link");
  EXPECT_EQ(report["search"]["frame_pairs"], 4 * 900);
  EXPECT_TRUE(report["graph"]["strongly_connected"].get<bool>());
  EXPECT_TRUE(report["transitionable"].contains("mean_percent"));
  EXPECT_GT(report["pacing"]["clip_skeleton_speed_p99_m_per_frame"].get<double>(), 0);
  EXPECT_EQ(report["facing"]["transitions"].size(), g.transitions.size());
  EXPECT_EQ(report["waits"]["worst_frames"].get<int>() >= 0, true);
}

TEST_F(LinkCommand, TransitionLengthBoundsAndJumpAreOptions) {
  std::string out;
  const std::string cmd = program() + " link " + dir.str("idle.clip") + " " + dir.str("crouch.clip") + " --out " +
                          dir.str("graph") + " --min-transition-frames 7 --max-transition-frames 7 --min-jump 0.5" +
                          " --no-heatmaps --report " + dir.str("report.json");
  ASSERT_EQ(test::runCommand(cmd, &out), 0) << out;
  const MotionGraph g = MotionGraph::load(dir.str("graph/graph.json"));
  ASSERT_FALSE(g.transitions.empty());
  for (const Transition& t : g.transitions) {
    EXPECT_EQ(t.length, 7u);
    if (t.from_clip == t.to_clip) {
      EXPECT_GE(std::abs(static_cast<int>(t.from_frame) - static_cast<int>(t.to_frame)), 15);
    }
  }
  out.clear();
  EXPECT_EQ(test::runCommand(program() + " link " + dir.str("idle.clip") + " --out " + dir.str("g") +
                                 " --min-transition-frames 9 --max-transition-frames 5",
                             &out),
            1);
  EXPECT_NE(out.find("--min-transition-frames"), std::string::npos) << out;
  out.clear();
  EXPECT_NE(test::runCommand(program() + " link " + dir.str("idle.clip") + " --out " + dir.str("g") + " --min-jump -1",
                             &out),
            0);
  EXPECT_NE(out.find("--min-jump"), std::string::npos) << out;
}

TEST_F(LinkCommand, MissingFileIsAClearError) {
  std::string out;
  EXPECT_EQ(test::runCommand(program() + " link " + dir.str("idle.clip") + " " + dir.str("nope.clip") + " --out " +
                                 dir.str("g"),
                             &out),
            1);
  EXPECT_NE(out.find("mugen-preprocess: error: " + dir.str("nope.clip") + ": no such clip file"), std::string::npos) << out;
  EXPECT_FALSE(std::filesystem::exists(dir.str("g/graph.json")));
}

TEST_F(LinkCommand, CorruptClipIsAClearError) {
  auto bytes = readFileBytes(dir.str("crouch.clip"));
  bytes[bytes.size() / 2] ^= 0x5a;
  writeFileAtomic(dir.str("bad.clip"), std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
  std::string out;
  EXPECT_EQ(test::runCommand(program() + " link " + dir.str("idle.clip") + " " + dir.str("bad.clip") + " --out " +
                                 dir.str("g"),
                             &out),
            1);
  EXPECT_NE(out.find("mugen-preprocess: error: " + dir.str("bad.clip")), std::string::npos) << out;
  EXPECT_FALSE(std::filesystem::exists(dir.str("g/graph.json")));

  writeFileAtomic(dir.str("short.clip"), "MUGEN");
  out.clear();
  EXPECT_EQ(test::runCommand(program() + " link " + dir.str("short.clip") + " --out " + dir.str("g"), &out), 1);
  EXPECT_NE(out.find(dir.str("short.clip")), std::string::npos) << out;
}

TEST_F(LinkCommand, BadOptionsAreRejected) {
  LinkOptions o;
  o.clips = {dir.str("idle.clip"), dir.str("idle.clip")};
  o.out = dir.str("g");
  try {
    runLink(o);
    FAIL() << "a clip given twice was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("already given"), std::string::npos) << e.what();
  }
  o.clips = {dir.str("idle.clip")};
  o.search.threshold = 0;
  EXPECT_THROW(runLink(o), Error);
  std::string out;
  EXPECT_NE(test::runCommand(program() + " link " + dir.str("idle.clip") + " --out " + dir.str("g") + " --window x", &out), 0);
}

}  // namespace
}  // namespace mugen::link
