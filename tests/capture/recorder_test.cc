// The recorder with cameras injected through its CameraOpener (no Aravis, no network): what
// status shows per camera (frame rate, drops, temperature, reconnects), free disk and minutes
// left, a camera that disconnects and returns while the others go on, a write queue that
// overflows being recorded as missing sets rather than lost silently, and software triggers
// whose threads stall (at the take's start and in its middle) without empty or shifted sets.
#include "capture/recorder/recorder.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <mutex>
#include <thread>

#include "core/error.h"
#include "core/take.h"
#include "tests/support/test_support.h"

using namespace mugen;
using namespace mugen::capture;

namespace {

// Free-running at 30 fps: frame k carries k in its first 8 bytes. Reports a temperature and a
// stream failure every 10 frames; `die_after` frames into its life it disconnects once.
class StubCamera final : public CameraSource {
 public:
  StubCamera(std::string name, int die_after, std::atomic<int>* opened)
      : name_(std::move(name)), die_after_(die_after) {
    ++*opened;
  }
  const std::string& name() const override { return name_; }
  std::string serial() const override { return "stub-" + name_; }
  int width() const override { return 64; }
  int height() const override { return 48; }
  PixelFormat format() const override { return PixelFormat::kMono8; }
  void start() override { t0_ = steadySeconds(); }
  void stop() override {}
  std::optional<CameraFrame> grab(double timeout_s) override {
    const double when = t0_ + static_cast<double>(k_ + 1) / 30.0;
    const double now = steadySeconds();
    if (when - now > timeout_s) {
      std::this_thread::sleep_for(std::chrono::duration<double>(timeout_s));
      return std::nullopt;
    }
    if (when > now) std::this_thread::sleep_for(std::chrono::duration<double>(when - now));
    if (die_after_ > 0 && static_cast<int>(k_) >= die_after_) throw Error("camera " + name_, "gone (unplugged)");
    CameraFrame f;
    f.frame_id = ++k_;
    // Stamped with its capture moment, as a camera's own timestamp would be: a grab thread
    // woken late on a loaded machine does not make the frame late (the sync's handling of late
    // frames has its own tests; this stub is for status and recovery).
    f.host_time_s = when;
    f.image.width = 64;
    f.image.height = 48;
    f.image.format = PixelFormat::kMono8;
    f.image.data.assign(64 * 48, static_cast<uint8_t>(k_));
    if (k_ % 10 == 0) ++failures_;
    return f;
  }
  CameraStats stats() override {
    CameraStats s;
    s.frames = k_;
    s.failures = failures_;
    s.temperature_c = 41.5;
    return s;
  }

 private:
  std::string name_;
  int die_after_;
  double t0_ = 0;
  std::atomic<uint64_t> k_{0};
  std::atomic<uint64_t> failures_{0};
};

StudioConfig stubStudio(const std::string& takes, int cameras) {
  StudioConfig c;
  c.name = "stub";
  c.takes_dir = takes;
  c.fps = 30;
  c.sync = SyncMode::kSoftware;
  c.reconnect_interval_s = 0.2;
  c.realtime = false;
  for (int i = 0; i < cameras; ++i) {
    CameraConfig cc;
    cc.name = "cam" + std::to_string(i);
    cc.backend = "aravis";
    cc.device_id = "stub";
    cc.trigger = Trigger::kFreeRun;
    cc.width = 64;
    cc.height = 48;
    c.cameras.push_back(cc);
  }
  return c;
}

nlohmann::json camStatus(Recorder& rec, size_t i) { return rec.status()["cameras"][i]; }

// Holds the software triggers of chosen cameras: each such trigger call waits inside the call
// until the test opens the gate (a trigger round trip to a starved camera). With arm_on_stats,
// a camera is held from the moment the recorder reads its statistics, which startTake does
// last for each camera before it plans the take's first tick: the trigger threads are then
// held in triggers from before the take, whatever the timing.
struct TriggerGate {
  std::mutex m;
  std::condition_variable cv;
  std::vector<bool> hold = std::vector<bool>(8, false);
  bool arm_on_stats = false;
  int waiting = 0;
  void close(size_t cam) {
    std::lock_guard<std::mutex> l(m);
    hold[cam] = true;
  }
  void armOnStats() {
    std::lock_guard<std::mutex> l(m);
    arm_on_stats = true;
  }
  void statsRead(size_t cam) {
    std::lock_guard<std::mutex> l(m);
    if (arm_on_stats) hold[cam] = true;
  }
  void open() {
    {
      std::lock_guard<std::mutex> l(m);
      hold.assign(hold.size(), false);
      arm_on_stats = false;
    }
    cv.notify_all();
  }
  bool waitHeld(int n, double timeout_s) {
    std::unique_lock<std::mutex> l(m);
    return cv.wait_for(l, std::chrono::duration<double>(timeout_s), [&] { return waiting >= n; });
  }
  void pass(size_t cam) {
    std::unique_lock<std::mutex> l(m);
    if (!hold[cam]) return;
    ++waiting;
    cv.notify_all();
    cv.wait(l, [&] { return !hold[cam]; });
    --waiting;
  }
};

// One frame per software trigger, its device counter advancing by one per trigger (as a GigE
// camera's block id does) and the moment the trigger reached it stamped in its first 8 bytes;
// the frame is delivered once the trigger call returns.
class TriggeredStub final : public CameraSource {
 public:
  TriggeredStub(std::string name, size_t index, TriggerGate* gate) : name_(std::move(name)), index_(index), gate_(gate) {}
  const std::string& name() const override { return name_; }
  std::string serial() const override { return "trig-" + name_; }
  int width() const override { return 32; }
  int height() const override { return 24; }
  PixelFormat format() const override { return PixelFormat::kMono8; }
  void start() override {}
  void stop() override {}
  void softwareTrigger() override {
    // The command reaches the camera at once; what the gate holds is its acknowledgement.
    const double t = steadySeconds();
    gate_->pass(index_);
    std::lock_guard<std::mutex> l(m_);
    fired_.push_back(t);
    cv_.notify_all();
  }
  bool softwareTriggered() const override { return true; }
  std::optional<CameraFrame> grab(double timeout_s) override {
    std::unique_lock<std::mutex> l(m_);
    if (!cv_.wait_for(l, std::chrono::duration<double>(timeout_s), [&] { return !fired_.empty(); })) return std::nullopt;
    const double t = fired_.front();
    fired_.pop_front();
    CameraFrame f;
    f.frame_id = ++k_;
    f.host_time_s = t + 0.002;
    f.image.width = 32;
    f.image.height = 24;
    f.image.format = PixelFormat::kMono8;
    f.image.data.assign(32 * 24, 0);
    std::memcpy(f.image.data.data(), &t, sizeof t);
    return f;
  }
  CameraStats stats() override {
    gate_->statsRead(index_);
    return {};
  }

 private:
  std::string name_;
  size_t index_;
  TriggerGate* gate_;
  std::mutex m_;
  std::condition_variable cv_;
  std::deque<double> fired_;
  uint64_t k_ = 0;
};

StudioConfig triggeredStudio(const std::string& takes, int cameras) {
  StudioConfig c = stubStudio(takes, cameras);
  c.sync = SyncMode::kHardware;  // trigger order, by the device counters
  for (auto& cc : c.cameras) {
    cc.trigger = Trigger::kSoftware;
    cc.width = 32;
    cc.height = 24;
  }
  return c;
}

double triggerStamp(const Image& img) {
  double t = 0;
  std::memcpy(&t, img.data.data(), sizeof t);
  return t;
}

// Every set holds a frame of some camera, the frames of one set answer triggers of one tick,
// and each camera's missing frames are all counted as dropped (with a reason in the log).
void expectSetsAlignedAndAccounted(const TakeReader& r) {
  ASSERT_GT(r.frameCount(), 10u);
  std::vector<uint64_t> missing(r.cameraCount(), 0);
  for (uint32_t k = 0; k < r.frameCount(); ++k) {
    const auto set = r.readSet(k);
    std::optional<double> first;
    for (size_t c = 0; c < set.size(); ++c) {
      if (!set[c]) {
        ++missing[c];
        continue;
      }
      const double t = triggerStamp(*set[c]);
      if (!first) first = t;
      EXPECT_NEAR(t, *first, 0.5 / 30) << "set " << k << " camera " << c << ": frames of different ticks";
    }
    EXPECT_TRUE(first) << "set " << k << " has no frame of any camera";
  }
  for (size_t c = 0; c < r.cameraCount(); ++c) {
    EXPECT_EQ(r.info().cameras[c].incomplete, missing[c]) << r.info().cameras[c].name;
    EXPECT_GE(r.info().cameras[c].dropped, missing[c]) << r.info().cameras[c].name << ": a set lost silently";
  }
}

}  // namespace

TEST(Recorder, StatusShowsRateDropsTemperatureDiskAndMinutesLeft) {
  test::TempDir tmp;
  std::atomic<int> opened{0};
  Recorder rec(stubStudio(tmp.str("takes"), 2), Rig{}, [&](const StudioConfig& s, size_t i) {
    return std::make_unique<StubCamera>(s.cameras[i].name, 0, &opened);
  });
  rec.start(true);
  ASSERT_TRUE(rec.waitStreaming(5, 5));
  rec.startTake(tmp.str("take"), 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(1600));
  const auto st = rec.status();
  EXPECT_TRUE(st["recording"].get<bool>());
  EXPECT_GT(st["free_disk_bytes"].get<double>(), 0);
  // 2 cameras x 64x48 Mono8 x 30 fps = 184 kB/s.
  EXPECT_NEAR(st["recording_minutes_left"].get<double>(), st["free_disk_bytes"].get<double>() / (2 * 64 * 48 * 30.0) / 60,
              1e-6 * st["recording_minutes_left"].get<double>());
  for (const auto& c : st["cameras"]) {
    EXPECT_NEAR(c["fps"].get<double>(), 30, 3) << c.dump();
    EXPECT_DOUBLE_EQ(c["temperature_c"].get<double>(), 41.5);
    EXPECT_TRUE(c["connected"].get<bool>());
    // A stream failure every 10 frames: about 4 during the 1.6 s of the take so far.
    EXPECT_GE(c["take_dropped"].get<uint64_t>(), 3u) << c.dump();
    EXPECT_LE(c["take_dropped"].get<uint64_t>(), 6u) << c.dump();
    EXPECT_GE(c["take_frames"].get<uint64_t>(), 30u) << c.dump();
  }
  const auto info = rec.stopTake();
  ASSERT_TRUE(info);
  EXPECT_EQ(info->status, "complete");
  TakeReader r(tmp.str("take"));
  for (const auto& c : r.info().cameras) {
    EXPECT_GE(c.dropped, 3u) << c.name;  // the stream failures are in take.json too
    EXPECT_LE(c.dropped, 8u) << c.name;
  }
  rec.shutdown();
}

TEST(Recorder, CameraThatDisconnectsIsReportedAndReconnectedWhileTheOthersGoOn) {
  test::TempDir tmp;
  std::atomic<int> opened{0};
  std::atomic<int> cam1_opens{0};
  Recorder rec(stubStudio(tmp.str("takes"), 2), Rig{}, [&](const StudioConfig& s, size_t i) {
    // Camera 1 disconnects 20 frames after its first opening; its second life goes on.
    const int die = (i == 1 && cam1_opens++ == 0) ? 20 : 0;
    return std::make_unique<StubCamera>(s.cameras[i].name, die, &opened);
  });
  rec.start(true);
  rec.startTake(tmp.str("take"), 0);
  bool saw_gone = false;
  for (int k = 0; k < 100 && !saw_gone; ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    const auto c = camStatus(rec, 1);
    if (!c["connected"].get<bool>()) {
      saw_gone = true;
      EXPECT_NE(c["error"].get<std::string>().find("gone (unplugged)"), std::string::npos) << c.dump();
    }
  }
  ASSERT_TRUE(saw_gone);
  const uint64_t cam0_then = camStatus(rec, 0)["frames"].get<uint64_t>();
  bool back = false;
  for (int k = 0; k < 150 && !back; ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    back = camStatus(rec, 1)["connected"].get<bool>();
  }
  ASSERT_TRUE(back);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const auto c1 = camStatus(rec, 1);
  EXPECT_EQ(c1["reconnects"].get<uint64_t>(), 1u);
  EXPECT_EQ(c1["error"].get<std::string>(), "");
  EXPECT_GT(camStatus(rec, 0)["frames"].get<uint64_t>(), cam0_then + 5);  // camera 0 went on
  const auto info = rec.stopTake();
  ASSERT_TRUE(info);
  EXPECT_EQ(info->status, "complete");
  // The sets while camera 1 was away are incomplete (camera 1 missing), camera 0 is in all.
  TakeReader r(tmp.str("take"));
  EXPECT_FALSE(r.info().incomplete_sets.empty());
  EXPECT_EQ(r.info().cameras[0].incomplete, 0u);
  EXPECT_GE(r.info().cameras[1].incomplete, 3u);
  EXPECT_EQ(opened.load(), 3);
  rec.shutdown();
}

TEST(Recorder, FullWriteQueueRecordsSetsAsMissingAndCountsTheFrames) {
  test::TempDir tmp;
  std::atomic<int> opened{0};
  Recorder rec(stubStudio(tmp.str("takes"), 2), Rig{}, [&](const StudioConfig& s, size_t i) {
    return std::make_unique<StubCamera>(s.cameras[i].name, 0, &opened);
  });
  rec.setMaxQueueBytes(1000);  // smaller than one set: nothing fits
  rec.start(true);
  rec.startTake(tmp.str("take"), 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(700));
  const auto info = rec.stopTake();
  rec.shutdown();
  ASSERT_TRUE(info);
  TakeReader r(tmp.str("take"));
  ASSERT_GT(r.frameCount(), 5u);
  EXPECT_EQ(r.info().incomplete_sets.size(), r.frameCount());
  EXPECT_EQ(r.info().dropped_sets, r.frameCount());
  for (const auto& c : r.info().cameras) {
    EXPECT_EQ(c.frames_recorded, 0u);
    EXPECT_GE(c.dropped, r.frameCount() - 2) << c.name;  // every frame that came is counted
  }
}

namespace {
// Three cameras whose triggers pass through `gate`, started.
std::unique_ptr<Recorder> gatedRecorder(const test::TempDir& tmp, TriggerGate* gate) {
  auto rec = std::make_unique<Recorder>(triggeredStudio(tmp.str("takes"), 3), Rig{}, [gate](const StudioConfig& s, size_t i) {
    return std::make_unique<TriggeredStub>(s.cameras[i].name, i, gate);
  });
  rec->start(true);
  return rec;
}
}  // namespace

TEST(Recorder, TakeBeginsAtTheFirstTickATriggerWasFiredForWhenTriggerThreadsStallAtTheStart) {
  test::TempDir tmp;
  TriggerGate gate;
  const auto rec_ptr = gatedRecorder(tmp, &gate);
  Recorder& rec = *rec_ptr;
  ASSERT_TRUE(rec.waitStreaming(5, 5));
  // Every trigger thread is held inside a trigger from before the take, and stays there past
  // the take's planned first ticks.
  gate.armOnStats();
  rec.startTake(tmp.str("take"), 0);
  ASSERT_TRUE(gate.waitHeld(3, 5));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  gate.open();
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  const auto info = rec.stopTake();
  rec.shutdown();
  ASSERT_TRUE(info);
  TakeReader r(tmp.str("take"));
  expectSetsAlignedAndAccounted(r);
  const auto set0 = r.readSet(0);
  EXPECT_TRUE(std::any_of(set0.begin(), set0.end(), [](const auto& f) { return f.has_value(); }))
      << "the take begins with a set no camera was asked for";
}

TEST(Recorder, CameraWhoseTriggerThreadStallsMidTakeKeepsItsLaterFramesInTheirSets) {
  test::TempDir tmp;
  TriggerGate gate;
  const auto rec_ptr = gatedRecorder(tmp, &gate);
  Recorder& rec = *rec_ptr;
  ASSERT_TRUE(rec.waitStreaming(5, 5));
  rec.startTake(tmp.str("take"), 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(400));
  gate.close(1);  // camera 1's trigger thread misses about 6 ticks
  ASSERT_TRUE(gate.waitHeld(1, 5));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  gate.open();
  std::this_thread::sleep_for(std::chrono::milliseconds(800));
  const auto info = rec.stopTake();
  rec.shutdown();
  ASSERT_TRUE(info);
  TakeReader r(tmp.str("take"));
  expectSetsAlignedAndAccounted(r);
  EXPECT_GE(r.info().cameras[1].incomplete, 4u);  // the ticks it missed
}
