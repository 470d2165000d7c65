// The recorder through Aravis's in-process Fake interface (no network at all): every recorded
// pixel is checked against what the fake camera sent (camera id and frame number stamped in).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>

#include <nlohmann/json.hpp>

#include "capture/aravis/test_pattern.h"
#include "capture/camera/open_camera.h"
#include "capture/config/studio_config.h"
#include "capture/recorder/recorder.h"
#include "core/take.h"
#include "tests/capture/netns.h"
#include "tests/capture/stamped_take.h"

using namespace mugen;
using namespace mugen::capture;

namespace {

StudioConfig fakeStudio(int cameras, int w, int h, double fps, const std::string& takes) {
  nlohmann::json j = {{"name", "fake"}, {"fps", fps}, {"takes_dir", takes},
                      {"aravis", {{"discovery", false}, {"interfaces", {"Fake"}}}}};
  for (int i = 0; i < cameras; ++i)
    j["cameras"].push_back({{"name", "cam" + std::to_string(i)}, {"device_id", "Fake_1"}, {"width", w},
                            {"height", h}, {"test_stamp", true}, {"trigger", "free"}});
  return StudioConfig::parse(j.dump(), "fake-studio.json");
}

}  // namespace

TEST(AravisFake, RecordsStampedFramesInSync) {
  if (!test::enterPrivateNetns()) return;
  test::TempDir tmp;
  const int kCams = 4, kSets = 60;
  auto cfg = fakeStudio(kCams, 640, 480, 30, tmp.str("takes"));
  Recorder rec(cfg, Rig{});
  rec.start(true);
  ASSERT_TRUE(rec.waitStreaming(3, 10));
  rec.startTake(tmp.str("take"), kSets);
  ASSERT_TRUE(rec.waitTakeEnded(30));
  auto info = rec.stopTake();
  rec.shutdown();
  ASSERT_TRUE(info);
  EXPECT_EQ(info->status, "complete") << info->error;
  TakeReader r(tmp.str("take"));
  ASSERT_EQ(r.frameCount(), static_cast<uint32_t>(kSets));
  // Every set complete, unless a fake skipped that tick (its thread woke a whole period late):
  // then only that camera is absent, and nothing it produced is missing.
  const auto gaps = test::expectStampedTakeIntact(r, kSets, "fake studio");
  EXPECT_EQ(gaps.absent, gaps.skipped) << r.info().incomplete_sets.size() << " incomplete sets";
  for (const auto& c : r.info().cameras) EXPECT_EQ(c.dropped, 0u) << c.name;
}

// A stamped fake camera's frames carry their exposure, as a camera's timestamp does: the
// multiple of the frame period its thread slept for, not the moment the thread got to fill the
// buffer (on a busy host that is late by the wake-up delay, and the sync read it as lateness).
TEST(AravisFake, StampedFramesCarryTheirExposureTime) {
  if (!test::enterPrivateNetns()) return;
  test::TempDir tmp;
  auto cfg = fakeStudio(1, 64, 48, 30, tmp.str("takes"));
  auto cam = openCamera(cfg, 0);
  cam->start();
  const double period = 33333e-6;  // the fake's frame period register holds whole microseconds
  std::vector<double> t;
  for (int i = 0; i < 20 && t.size() < 12; ++i)
    if (auto f = cam->grab(1.0)) t.push_back(f->device_time_s);
  cam->stop();
  ASSERT_GE(t.size(), 12u);
  for (size_t i = 0; i < t.size(); ++i) {
    const double phase = std::fmod(t[i], period);
    EXPECT_TRUE(phase < 1e-6 || period - phase < 1e-6) << "frame " << i << " phase " << phase * 1e3 << " ms";
    if (i) {
      EXPECT_NEAR(std::fmod(t[i] - t[i - 1] + 0.5 * period, period), 0.5 * period, 2e-6) << "frame " << i;
    }
  }
}
