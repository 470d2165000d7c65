// Headless playback of small synthetic graphs: rendering through the stereo modes, parallax,
// streaming failures and bad graphs. The virtual-studio graph is exercised end to end in
// tests/runtime/runtime_integration_test.cc.
#include "runtime/playback.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/clip.h"
#include "core/error.h"
#include "core/gl/context.h"
#include "tests/support/egl_test.h"
#include "tests/support/loop_graph.h"
#include "tests/support/test_support.h"

namespace mugen::runtime {
namespace {

Mesh box(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, Rgb color) {
  Mesh m;
  for (int i = 0; i < 8; ++i)
    m.positions.push_back({(i & 1) ? hi.x() : lo.x(), (i & 2) ? hi.y() : lo.y(),
                           (i & 4) ? hi.z() : lo.z()});
  // Outward, counter-clockwise seen from outside.
  m.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                 {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  m.colors.assign(8, color);
  m.computeNormals();
  return m;
}

// Writes clips of `frames` frames each (a box "performer" swaying by clip index) and a graph
// linking them in a ring with self loops; returns the graph folder.
std::string writeGraph(const test::TempDir& dir, int nclips, uint32_t frames,
                       const Mesh* fixed_mesh = nullptr) {
  const auto mesh = [&](uint32_t f, int c) {
    const float sway = 0.05f * std::sin(0.2f * f + c);
    return fixed_mesh ? *fixed_mesh
                      : box({-0.2f + sway, -0.15f, 0}, {0.2f + sway, 0.15f, 1.7f},
                            Rgb{static_cast<uint8_t>(200 - 40 * c), 120, 60});
  };
  test::writeLoopGraph(dir.str(), nclips, frames, mesh, [&](MotionGraph& g, const Transition& self) {
    Transition next = self;
    next.from_frame = frames / 2;
    next.to_clip = (self.from_clip + 1) % nclips;
    next.to_frame = 3;
    g.transitions.push_back(next);
  });
  return dir.str();
}

using PlaybackGl = test::EglTest;

// Rendered playback of a synthetic graph, each eye width x height, in the given stereo mode.
PlaybackOptions rendered(const std::string& graph_dir, int width, int height, StereoMode stereo) {
  PlaybackOptions po;
  po.graph_dir = graph_dir;
  po.config.eye_width = width;
  po.config.eye_height = height;
  po.stereo = stereo;
  return po;
}

TEST_F(PlaybackGl, HeadlessFramesShowTheAvatarWhereItStands) {
  test::TempDir dir;
  const PlaybackOptions po = rendered(writeGraph(dir, 2, 40), 320, 360, StereoMode::kMono);
  Playback p(po);
  // The performer stands at the origin; the centre eye sees it in the middle of the picture.
  const EyeView v = offAxisView(po.config.screen, po.config.head.position, 0.05, 50);
  const glm::dvec4 c = v.projection * v.view * glm::dvec4(0, 0, 0.85, 1);
  const int cx = static_cast<int>((c.x / c.w + 1) / 2 * 320);
  const int cy = static_cast<int>((1 - (c.y / c.w + 1) / 2) * 360);
  for (int i = 0; i < 30; ++i) {
    p.step();
    const Image img = p.readImage();
    ASSERT_EQ(img.width, 320);
    const uint8_t* px = &img.data[(static_cast<size_t>(cy) * img.width + cx) * 3];
    // The box's colour (red-dominant), not the dark background.
    EXPECT_GT(px[0], 60) << "frame " << i;
    EXPECT_GT(px[0], px[2]) << "frame " << i;
    // And the corner of the picture is background.
    EXPECT_LT(img.data[0] + img.data[1] + img.data[2], 90) << "frame " << i;
  }
}

// Centroid x of the strongly red pixels in columns [x0, x1).
double redCentroid(const Image& img, int x0, int x1) {
  double sx = 0, n = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = x0; x < x1; ++x) {
      const uint8_t* p = &img.data[(static_cast<size_t>(y) * img.width + x) * 3];
      if (p[0] > 120 && p[1] < 60 && p[2] < 60) {
        sx += x - x0;
        ++n;
      }
    }
  return n > 0 ? sx / n : -1;
}

TEST_F(PlaybackGl, SideBySideEyesDifferByTheExpectedParallax) {
  test::TempDir dir;
  // A 2 cm marker at eye height, 1 m behind the screen plane (3 m from the eyes, the screen at
  // 2 m): parallax = separation * (3 - 2) / 3 on the screen.
  Mesh marker = box({-0.01f, -0.01f, 1.59f}, {0.01f, 0.01f, 1.61f}, Rgb{255, 0, 0});
  PlaybackOptions po = rendered(writeGraph(dir, 1, 20, &marker), 1000, 600, StereoMode::kSideBySide);
  po.config.eye_separation = 0.065;
  Playback p(po);
  p.step();
  const Image img = p.readImage();
  ASSERT_EQ(img.width, 2000);
  const double left = redCentroid(img, 0, 1000), right = redCentroid(img, 1000, 2000);
  ASSERT_GE(left, 0);
  ASSERT_GE(right, 0);
  const double px_per_m = 1000 / po.config.screen.width();
  const double expected = 0.065 * (3.0 - 2.0) / 3.0 * px_per_m;
  EXPECT_NEAR(right - left, expected, 1.0) << "left " << left << " right " << right;
}

TEST_F(PlaybackGl, AnaglyphAndTopBottomCompose) {
  test::TempDir dir;
  PlaybackOptions po = rendered(writeGraph(dir, 1, 20), 200, 220, StereoMode::kTopBottom);
  {
    Playback p(po);
    p.step();
    const Image img = p.readImage();
    EXPECT_EQ(img.width, 200);
    EXPECT_EQ(img.height, 440);
  }
  po.stereo = StereoMode::kAnaglyph;
  Playback p(po);
  p.step();
  const Image img = p.readImage();
  EXPECT_EQ(img.width, 200);
  EXPECT_EQ(img.height, 220);
}

TEST(Playback, CorruptFrameTakesItsClipOutAndPlaybackGoesOn) {
  test::TempDir dir;
  PlaybackOptions po;
  po.graph_dir = writeGraph(dir, 3, 40);
  po.render = false;
  po.config.mode = "random";
  po.event_log_path = dir.str("events.jsonl");
  // Flip bytes in the middle of motion1's file: one of its frames fails its checksum.
  {
    const std::string path = dir.str("motion1.clip");
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekg(0, std::ios::end);
    const auto size = static_cast<long>(f.tellg());
    for (long off = size / 2; off < size / 2 + 64; ++off) {
      f.seekp(off);
      f.put(static_cast<char>(0x5A));
    }
  }
  Playback p(po);
  for (int i = 0; i < 3000; ++i) p.step();
  const auto report = p.report();
  EXPECT_EQ(report["clips_removed"], 1);
  std::ifstream log(po.event_log_path);
  std::string line, all;
  while (std::getline(log, line)) all += line + "\n";
  EXPECT_NE(all.find("\"clip_failed\""), std::string::npos);
  EXPECT_NE(all.find("motion1.clip"), std::string::npos) << "the error names the file";
  // After the failure, motion1 is never shown again.
  EXPECT_EQ(p.player().paths().alive[1][0], 0);
}

TEST(Playback, BadGraphsAreClearErrors) {
  test::TempDir dir;
  PlaybackOptions po;
  po.render = false;
  po.graph_dir = dir.str();
  test::expectError([&] { Playback p(po); }, {"graph.json"});
  writeGraph(dir, 2, 20);
  std::filesystem::remove(dir.str("motion1.clip"));
  test::expectError([&] { Playback p(po); }, {"motion1.clip"});
  writeGraph(dir, 2, 20);
  std::filesystem::resize_file(dir.str("motion0.clip"), 100);  // truncated
  test::expectError([&] { Playback p(po); }, {"motion0.clip"});
}

TEST(Playback, BadDirectorConfigNamesTheFileAndField) {
  test::TempDir dir;
  const std::string cfg = dir.str("runtime.json");
  std::ofstream(cfg) << R"({"player": {"mode": "random", "min_segment_s": -0.5}})";
  try {
    RuntimeConfig::load(cfg);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.where(), cfg + ": player.min_segment_s");
  }
  std::ofstream(cfg) << R"({"player": {"weights": {"motion0": 1, "dance": 3}}, "render": {"lighting": "relit"}})";
  PlaybackOptions po;
  po.render = false;
  po.config = RuntimeConfig::load(cfg);
  EXPECT_TRUE(po.config.relight);
  po.graph_dir = writeGraph(dir, 2, 20);
  try {
    Playback p(po);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.where(), cfg + ": player.weights.dance");
  }
  std::ofstream(cfg) << R"({"render": {"lighting": "dramatic"}})";
  EXPECT_THROW(RuntimeConfig::load(cfg), Error);
}

// The experience report comes with every run's report, from what was displayed.
TEST(Playback, ReportHasTheExperienceOfWhatWasShown) {
  test::TempDir dir;
  PlaybackOptions po;
  po.render = false;
  po.graph_dir = writeGraph(dir, 2, 40);
  Playback p(po);
  for (int i = 0; i < 900; ++i) p.step();  // 90 Hz display, 30 fps content: 300 content frames
  const nlohmann::json x = p.report()["experience"];
  EXPECT_EQ(x["content_frames"], 300);
  EXPECT_GT(x["captured_share"].get<double>(), 0.5);
  EXPECT_GT(x["transitions"].get<int>(), 0);
  EXPECT_NEAR(x["largest_turn_deg"].get<double>(), 0.0, 1e-9);
}

TEST(RuntimeProgram, UnsupportedAndUnavailableStereoModesFailCleanly) {
  test::TempDir dir;
  writeGraph(dir, 1, 20);
  const std::string bin = test::binDir() + "/runtime/mugen-runtime";
  std::string out;
  EXPECT_EQ(test::runCommand(bin + " " + dir.str() + " --stereo holographic --frames 1", &out), 1);
  EXPECT_NE(out.find("mugen-runtime: error: --stereo: unsupported stereo mode 'holographic'"),
            std::string::npos)
      << out;
  out.clear();
  EXPECT_EQ(test::runCommand(bin + " " + dir.str() + " --stereo quad-buffer --frames 1", &out), 1);
  EXPECT_NE(out.find("quad-buffer"), std::string::npos) << out;
  out.clear();
  EXPECT_EQ(test::runCommand(bin + " " + dir.str() + " --frames 3 --stereo anaglyph --out " +
                                 dir.str("run") + " --report " + dir.str("report.json"),
                             &out),
            0)
      << out;
  EXPECT_TRUE(std::filesystem::exists(dir.str("run/frames/frame_000002.png")));
  EXPECT_TRUE(std::filesystem::exists(dir.str("report.json")));
}

}  // namespace
}  // namespace mugen::runtime
