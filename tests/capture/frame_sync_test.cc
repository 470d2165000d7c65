#include "capture/sync/frame_sync.h"

#include <gtest/gtest.h>

#include <memory>

using namespace mugen::capture;

namespace {
CameraFrame frame(uint64_t id, double t, uint8_t tag) {
  CameraFrame f;
  f.frame_id = id;
  f.host_time_s = t;
  f.image.width = 1;
  f.image.height = 1;
  f.image.format = mugen::PixelFormat::kMono8;
  f.image.data = {tag};
  return f;
}
uint8_t tagOf(const FrameSet& s, size_t c) { return s.frames[c]->image.data[0]; }

// Two software-triggered cameras at 30 fps, tolerance 0.7 periods, patience 0.3 s.
std::unique_ptr<FrameSync> twoTriggeredCameras(SyncMode mode) {
  auto sync = std::make_unique<FrameSync>(2, mode, 30, 0.7 / 30, 0.3);
  sync->expectCameraTriggers(0);
  sync->expectCameraTriggers(1);
  return sync;
}
}  // namespace

TEST(FrameSync, HardwareOrderLeavesALostFrameOutInsteadOfShifting) {
  const double p = 1.0 / 30;
  FrameSync sync(2, SyncMode::kHardware, 30, 0.7 * p, 0.5);
  for (uint64_t k = 0; k < 6; ++k) {
    sync.push(0, frame(100 + k, 10 + k * p, static_cast<uint8_t>(k)));
    if (k != 2) sync.push(1, frame(7 + k, 10 + k * p + 0.003, static_cast<uint8_t>(k)));  // cam1 loses #2
  }
  auto sets = sync.poll(10 + 6 * p);
  auto rest = sync.flush();
  sets.insert(sets.end(), rest.begin(), rest.end());
  ASSERT_EQ(sets.size(), 6u);
  for (uint32_t k = 0; k < 6; ++k) {
    EXPECT_EQ(sets[k].index, k);
    EXPECT_EQ(tagOf(sets[k], 0), k);
    if (k == 2) {
      EXPECT_FALSE(sets[k].frames[1].has_value());
    } else {
      ASSERT_TRUE(sets[k].frames[1].has_value()) << k;
      EXPECT_EQ(tagOf(sets[k], 1), k);  // not shifted onto set 2
    }
  }
}

TEST(FrameSync, HardwareOrderUnwraps16BitBlockIds) {
  const double p = 1.0 / 30;
  FrameSync sync(1, SyncMode::kHardware, 30, 0.7 * p, 0.5);
  const uint64_t ids[] = {65533, 65534, 65535, 1, 2};
  for (int k = 0; k < 5; ++k) sync.push(0, frame(ids[k], k * p, static_cast<uint8_t>(k)));
  auto sets = sync.flush();
  ASSERT_EQ(sets.size(), 5u);
  for (int k = 0; k < 5; ++k) EXPECT_EQ(tagOf(sets[k], 0), k);
}

TEST(FrameSync, SoftwareModeMatchesByTimestampWithLatencyAndJitter) {
  const double p = 1.0 / 30;
  FrameSync sync(3, SyncMode::kSoftware, 30, 0.7 * p, 0.3);
  const double t0 = 100;
  for (uint32_t k = 0; k < 10; ++k) sync.addTrigger(k, t0 + k * p + (k % 3) * 0.001);
  for (uint32_t k = 0; k < 10; ++k) {
    const double tk = t0 + k * p + (k % 3) * 0.001;
    sync.push(0, frame(k, tk + 0.004, static_cast<uint8_t>(k)));
    // Camera 1 has a steady 12 ms transfer and one frame 20 ms later than that.
    sync.push(1, frame(k, tk + 0.012 + (k == 5 ? 0.020 : 0.0), static_cast<uint8_t>(k)));
    if (k != 7) sync.push(2, frame(k, tk + 0.002, static_cast<uint8_t>(k)));  // camera 2 misses 7
  }
  auto sets = sync.poll(t0 + 10 * p + 1);
  ASSERT_EQ(sets.size(), 10u);
  for (uint32_t k = 0; k < 10; ++k) {
    EXPECT_EQ(tagOf(sets[k], 0), k);
    EXPECT_EQ(tagOf(sets[k], 1), k) << "set " << k;
    if (k == 7)
      EXPECT_FALSE(sets[k].frames[2].has_value());
    else
      EXPECT_EQ(tagOf(sets[k], 2), k);
  }
  EXPECT_EQ(sync.dropped(0) + sync.dropped(1) + sync.dropped(2), 0u);
}

TEST(FrameSync, SoftwareModeCountsFramesOutsideTheTolerance) {
  const double p = 1.0 / 30;
  FrameSync sync(2, SyncMode::kSoftware, 30, 0.005, 0.1);
  sync.addTrigger(0, 0);
  sync.addTrigger(1, p);
  sync.push(0, frame(0, 0.001, 0));
  sync.push(1, frame(0, 0.002, 0));
  sync.push(0, frame(1, p + 0.001, 1));
  sync.push(1, frame(1, p + 0.015, 1));  // 13 ms late against a 5 ms tolerance
  sync.push(1, frame(1, p + 0.003, 1));  // a second frame for the same set
  auto sets = sync.poll(1);
  ASSERT_EQ(sets.size(), 2u);
  EXPECT_TRUE(sets[0].complete());
  EXPECT_TRUE(sets[1].frames[1].has_value());
  EXPECT_EQ(sync.dropped(1), 1u);
}

// Software-triggered cameras: a frame that comes before the camera's first trigger of the take
// answers an earlier trigger. It must not fill set 0 (found at 1024x768: it displaced the real
// answer, which then counted as dropped), and in trigger order the first frame after the
// camera's own first trigger is set 0 however late it comes.
TEST(FrameSync, FramesBeforeACamerasFirstTriggerAreNotTheTakes) {
  const double p = 1.0 / 30;
  for (const SyncMode mode : {SyncMode::kSoftware, SyncMode::kHardware}) {
    const auto sync_ptr = twoTriggeredCameras(mode);
    FrameSync& sync = *sync_ptr;
    // Frames 40 answer the trigger before the take; they arrive before set 0's triggers.
    sync.push(0, frame(40, 10 - 0.02, 99));
    sync.push(1, frame(40, 10 - 0.01, 99));
    for (uint32_t k = 0; k < 4; ++k) {
      sync.addCameraTrigger(0, k, 10 + k * p);
      sync.addCameraTrigger(1, k, 10 + k * p + 0.001);
      sync.push(0, frame(41 + k, 10 + k * p + 0.002, static_cast<uint8_t>(k)));
      // Camera 1 answers 16 ms late (more than half a period): still set k in both modes.
      sync.push(1, frame(41 + k, 10 + k * p + 0.017, static_cast<uint8_t>(k)));
    }
    auto sets = sync.poll(11);
    ASSERT_EQ(sets.size(), 4u) << static_cast<int>(mode);
    for (uint32_t k = 0; k < 4; ++k) {
      ASSERT_TRUE(sets[k].complete()) << k;
      EXPECT_EQ(tagOf(sets[k], 0), k);
      EXPECT_EQ(tagOf(sets[k], 1), k);
    }
    EXPECT_EQ(sync.dropped(0) + sync.dropped(1), 0u);
  }
}

// A trigger thread stalled past some ticks never fired them: the camera's device counter did
// not advance, so in trigger order its next frames answer the later triggers. The skipped sets
// lack the camera, counted as dropped (untriggered), and its later frames keep their sets.
TEST(FrameSync, SkippedSoftwareTriggersLeaveTheirSetsAndKeepLaterFramesInPlace) {
  const double p = 1.0 / 30;
  for (const SyncMode mode : {SyncMode::kSoftware, SyncMode::kHardware}) {
    const auto sync_ptr = twoTriggeredCameras(mode);
    FrameSync& sync = *sync_ptr;
    uint64_t id1 = 7;
    // Camera 1 missed set 0 (the take's first tick) and sets 3 and 4.
    for (uint32_t k = 0; k < 8; ++k) {
      sync.addTrigger(k, 10 + k * p);  // the tick thread's
      sync.addCameraTrigger(0, k, 10 + k * p);
      sync.push(0, frame(100 + k, 10 + k * p + 0.002, static_cast<uint8_t>(k)));
      if (k == 0 || k == 3 || k == 4) {
        sync.skipCameraTrigger(1, k);
        continue;
      }
      sync.addCameraTrigger(1, k, 10 + k * p + 0.001);
      sync.push(1, frame(++id1, 10 + k * p + 0.004, static_cast<uint8_t>(k)));
    }
    auto sets = sync.poll(11);
    ASSERT_EQ(sets.size(), 8u) << static_cast<int>(mode);
    for (uint32_t k = 0; k < 8; ++k) {
      EXPECT_EQ(tagOf(sets[k], 0), k) << static_cast<int>(mode);
      if (k == 0 || k == 3 || k == 4) {
        EXPECT_FALSE(sets[k].frames[1]) << k << " mode " << static_cast<int>(mode);
      } else {
        ASSERT_TRUE(sets[k].frames[1]) << k << " mode " << static_cast<int>(mode);
        EXPECT_EQ(tagOf(sets[k], 1), k) << static_cast<int>(mode);
      }
    }
    EXPECT_EQ(sync.dropped(0), 0u);
    EXPECT_EQ(sync.dropped(1), 3u);
    EXPECT_EQ(sync.dropReasons(1).untriggered, 3u);
  }
}

// Free-running (or externally triggered) cameras deliver the frames of one moment a fraction of
// a millisecond apart. A take that starts between them must not begin one camera at set 1 (seen
// in the daemon test, about one run in forty): the take's first set holds every camera's frame
// of one moment, wherever the start falls against the frames.
TEST(FrameSync, TakeStartingBetweenTwoCamerasFramesOfOneMomentKeepsThemTogether) {
  const double p = 1.0 / 30, x = 50;
  for (const SyncMode mode : {SyncMode::kSoftware, SyncMode::kHardware})
    for (const double lag : {0.0001, 0.001, 0.003})
      for (double start = x - p; start < x + p; start += 0.0005) {
        FrameSync sync(2, mode, 30, 0.7 * p, 0.3);
        sync.startAt(start);
        // In time order, frames from before the start included (a push can come late).
        for (uint32_t k = 0; k < 8; ++k)
          for (size_t c = 0; c < 2; ++c)
            sync.push(c, frame(200 + k, x + k * p + c * lag, static_cast<uint8_t>(k)));
        auto sets = sync.poll(x + 8 * p);
        auto rest = sync.flush();
        sets.insert(sets.end(), rest.begin(), rest.end());
        const std::string what = "mode " + std::to_string(static_cast<int>(mode)) + " lag " +
                                 std::to_string(lag) + " start " + std::to_string(start - x);
        ASSERT_GE(sets.size(), 5u) << what;
        for (size_t s = 0; s < sets.size(); ++s) {
          ASSERT_TRUE(sets[s].complete()) << what << ": set " << s;
          EXPECT_EQ(tagOf(sets[s], 0), tagOf(sets[s], 1)) << what << ": set " << s;
          EXPECT_EQ(tagOf(sets[s], 0), tagOf(sets[0], 0) + s) << what;
        }
        // The first set is the first moment after the start that no camera had begun before it.
        EXPECT_GE(x + tagOf(sets[0], 0) * p + lag, start) << what;
        EXPECT_EQ(sync.dropped(0) + sync.dropped(1), 0u) << what;
      }
}

// Free-running cameras: a frame delayed by more than (period - early slack) reads as early for
// the next set. It costs that one frame, but it must not move the grid: before the guard it
// moved the grid 0.2 periods early for good, and a later frame 0.6 periods late (within the 0.7
// tolerance) then landed a set late too, moving the grid further each time.
TEST(FrameSync, AVeryLateFrameDoesNotMoveTheFreeRunningGrid) {
  const double p = 1.0 / 30, x = 100.0;
  FrameSync sync(2, SyncMode::kSoftware, 30, 0.7 * p, 0.3);
  sync.startAt(x - 0.5 * p);
  const auto delay = [&](uint32_t k) {
    return k == 10 ? 0.8 * p : k == 20 ? 0.6 * p : k == 30 ? 0.65 * p : k == 40 ? 0.5 * p : 0.0;
  };
  std::vector<FrameSet> sets;
  for (uint32_t k = 0; k < 50; ++k) {
    // In arrival order: camera 1 on time (1 ms jitter), camera 0 delayed on some frames.
    sync.push(1, frame(500 + k, x + k * p + 0.001 * (k % 2), static_cast<uint8_t>(k)));
    sync.push(0, frame(70 + k, x + k * p + delay(k), static_cast<uint8_t>(k)));
    auto out = sync.poll(x + k * p);
    sets.insert(sets.end(), out.begin(), out.end());
  }
  auto rest = sync.flush();
  sets.insert(sets.end(), rest.begin(), rest.end());
  ASSERT_EQ(sets.size(), 50u);
  for (uint32_t s = 0; s < 50; ++s) {
    ASSERT_TRUE(sets[s].frames[1].has_value()) << "set " << s;
    EXPECT_EQ(tagOf(sets[s], 1), s) << "set " << s;
    if (s == 10) {
      EXPECT_FALSE(sets[s].frames[0].has_value()) << "frame 10 came 0.8 periods late: lost";
      continue;
    }
    ASSERT_TRUE(sets[s].frames[0].has_value()) << "set " << s;
    // Set 11 holds the lost frame 10 (it cannot be told from an early frame 11); every other
    // set holds camera 0's own frame, the late frames 20, 30 and 40 included.
    EXPECT_EQ(tagOf(sets[s], 0), s == 11 ? 10u : s) << "set " << s;
  }
  EXPECT_EQ(sync.dropReasons(0).duplicate, 1u);  // camera 0's frame 11
}
