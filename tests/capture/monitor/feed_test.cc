// The monitor feed in shared memory: nothing is copied until a monitor beats, then the newest
// frame and the plate come through whole; a bad segment is refused with its name.
#include "capture/monitor/feed.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <thread>

#include "core/error.h"

using namespace mugen;
using namespace mugen::capture::monitor;

namespace {
Image frame(int w, int h, uint8_t value) {
  Image img;
  img.width = w;
  img.height = h;
  img.format = PixelFormat::kMono8;
  img.data.assign(img.expectedSize(), value);
  return img;
}
}  // namespace

TEST(MonitorFeed, CopiesOnlyWhileAMonitorBeatsAndNeverTearsAFrame) {
  const std::string name = "/mugen-monitor-test-" + std::to_string(::getpid());
  FeedWriter w(name, {{"a", 64, 48, PixelFormat::kMono8}, {"b", 32, 24, PixelFormat::kMono8}}, static_cast<gid_t>(-1));
  FeedReader r(name);
  ASSERT_EQ(r.cameraCount(), 2u);
  EXPECT_EQ(r.camera(1).name, "b");
  EXPECT_EQ(r.camera(0).width, 64);
  w.offer(0, frame(64, 48, 1), 1, 0.0);
  EXPECT_EQ(w.framesFed(), 0u);  // no monitor yet
  FeedFrame got;
  EXPECT_FALSE(r.latest(0, 0, &got));
  r.heartbeat(0);
  w.offer(0, frame(64, 48, 2), 2, 0.5);
  w.offer(1, frame(64, 48, 9), 1, 0.5);  // too big for camera b's slots: not fed
  ASSERT_TRUE(r.latest(0, 0, &got));
  EXPECT_EQ(got.frame_count, 2u);
  EXPECT_EQ(got.image.data, frame(64, 48, 2).data);
  EXPECT_FALSE(r.latest(0, 2, &got));  // nothing newer
  EXPECT_FALSE(r.latest(1, 0, &got));
  // A writer overwriting as fast as it can: every frame read is one whole frame.
  std::atomic<bool> stop{false};
  std::thread t([&] {
    for (uint64_t n = 3; !stop; ++n) w.offer(0, frame(64, 48, static_cast<uint8_t>(n)), n, 0.0);
  });
  int read = 0;
  FeedFrame g;
  for (int i = 0; i < 2000; ++i)
    if (r.latest(0, 0, &g)) {
      ++read;
      for (uint8_t b : g.image.data) ASSERT_EQ(b, g.image.data[0]);
      ASSERT_EQ(g.image.data[0], static_cast<uint8_t>(g.frame_count));
    }
  stop = true;
  t.join();
  EXPECT_GT(read, 0);
  uint64_t v0 = 0, v1 = 0;
  EXPECT_FALSE(r.plate(1, &v0));
  w.setPlate(1, frame(32, 24, 7));
  auto p = r.plate(1, &v1);
  ASSERT_TRUE(p);
  EXPECT_EQ(p->data, frame(32, 24, 7).data);
  EXPECT_NE(v1, 0u);
}

TEST(MonitorFeed, MissingOrForeignSegmentIsRefusedWithItsName) {
  try {
    FeedReader r("/mugen-monitor-does-not-exist");
    FAIL() << "opened a missing segment";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/mugen-monitor-does-not-exist"), std::string::npos) << e.what();
  }
}
