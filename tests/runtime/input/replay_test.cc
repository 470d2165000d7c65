// Recordings round-trip bit for bit; bad recordings give clear errors; the stylus counts and
// ignores garbage; a HID source without its device keeps searching without throwing.
#include <gtest/gtest.h>

#include <fstream>

#include "core/error.h"
#include "runtime/input/hid_source.h"
#include "runtime/input/replay.h"
#include "runtime/input/scripted_path.h"
#include "runtime/input/stylus.h"
#include "tests/support/test_support.h"

namespace mugen::runtime::input {
namespace {

TEST(InputReplay, RoundTripsAndPlaysOnTime) {
  test::TempDir dir;
  Recording r;
  r.device = DeviceKind::kPen;
  r.reports = {{0.0, {2, 1, 0, 0}}, {0.5, {}}, {1.25, {0xff, 0x00, 0x7f}}};
  writeRecording(dir.str("pen.jsonl"), r);
  const Recording back = readRecording(dir.str("pen.jsonl"));
  EXPECT_EQ(back.device, DeviceKind::kPen);
  ASSERT_EQ(back.reports.size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(back.reports[i].t_s, r.reports[i].t_s);
    EXPECT_EQ(back.reports[i].bytes, r.reports[i].bytes);
  }
  ReplaySource src(back, 10.0);
  std::vector<TimedReport> out;
  src.poll(10.4, out);
  EXPECT_EQ(out.size(), 1u);
  src.poll(11.3, out);
  EXPECT_EQ(out.size(), 3u);
  EXPECT_EQ(src.status(), "finished");
}

void expectBad(const std::string& text, const std::string& why_part) {
  test::TempDir dir;
  const std::string p = dir.str("bad.jsonl");
  std::ofstream(p) << text;
  try {
    readRecording(p);
    ADD_FAILURE() << "accepted: " << text;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(why_part), std::string::npos) << e.what();
  }
}

TEST(InputReplay, BadRecordingsGiveClearErrors) {
  const std::string h = "{\"format\":\"mugen-input\",\"version\":1,\"device\":\"hydra\"}\n";
  expectBad("", "no header");
  expectBad("{\"format\":\"other\"}\n", "not a mugen input recording");
  expectBad("{\"format\":\"mugen-input\",\"version\":1,\"device\":\"wand\"}\n", "unknown input device");
  expectBad(h + "{\"t\":1,\"hex\":\"0g\"}\n", "bad.jsonl:2");
  expectBad(h + "{\"t\":1,\"hex\":\"abc\"}\n", "length");
  expectBad(h + "{\"t\":2,\"hex\":\"00\"}\n{\"t\":1,\"hex\":\"00\"}\n", "backwards");
  expectBad(h + "{\"t\":1}\n", "needs");
  expectBad(h + "not json\n", "not a JSON line");
}

TEST(InputStylus, CountsAndIgnoresGarbageAndFollowsAScriptedPath) {
  InputConfig cfg;
  cfg.world_from_device.translation() = Eigen::Vector3d(0, -1, 1);  // the base on a stand
  cfg.tip_offset = Eigen::Vector3d(0, 0, 0.1);
  const Recording path = hydraPath({{0, {0.2, 0, 1.2}}, {1, {0.4, 0, 1.2}}}, cfg, 100);
  EXPECT_EQ(path.reports.size(), 101u);
  Stylus s(cfg);
  EXPECT_FALSE(s.feed({0, {}}));
  EXPECT_FALSE(s.feed({0, std::vector<uint8_t>(51, 7)}));
  EXPECT_FALSE(s.feed({0, std::vector<uint8_t>(64, 0)}));
  EXPECT_FALSE(s.tipWorld().has_value());
  EXPECT_TRUE(s.feed(path.reports[50]));
  ASSERT_TRUE(s.tipWorld().has_value());
  EXPECT_NEAR((*s.tipWorld() - Eigen::Vector3d(0.3, 0, 1.2)).norm(), 0, 1.5e-3);  // mm rounding
  EXPECT_EQ(s.accepted(), 1u);
  EXPECT_EQ(s.rejected(), 3u);
}

TEST(InputHid, WithoutTheDeviceKeepsSearching) {
  InputConfig cfg;
  cfg.device = DeviceKind::kHydra;
  cfg.reconnect_interval_s = 0.01;
  HidSource src(cfg);
  std::vector<TimedReport> out;
  for (int i = 0; i < 3; ++i) src.poll(i * 0.02, out);
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(src.state(), ConnectionState::kSearching);
  EXPECT_EQ(src.connects(), 0u);
}

}  // namespace
}  // namespace mugen::runtime::input
