// The recorder: keeps every camera of a studio streaming (reopening one that disconnects while
// the others go on), fires software triggers, assembles frame sets (FrameSync) and, during a
// take, streams them to disk through TakeWriter. A write error ends the take cleanly ("aborted",
// the error in status and take.json) and keeps what was written.
//
// Threads: one grab and one trigger thread per camera (raised priority where permitted, see
// thread_priority.h), a tick thread, the assembler (FrameSync -> write queue) and the writer
// (write queue -> TakeWriter), and beside them the compression workers (FrameEncoder), which
// encode queued frames while the writer waits for each set at most the studio's
// codec_patience_s before writing what is left raw. Only the writer touches the disk, so a slow disk delays neither
// the cameras nor the control socket; the queue is bounded (max_queue_bytes) and a set that
// does not fit is recorded as missing and counted, never silently lost.
#pragma once

#include <atomic>
#include <condition_variable>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <sys/types.h>

#include <thread>
#include <vector>

#include "capture/camera/camera.h"
#include "capture/config/studio_config.h"
#include "capture/recorder/frame_encoder.h"
#include "capture/sync/frame_sync.h"
#include "core/rig.h"
#include "core/take.h"

namespace mugen::capture {

namespace monitor {
class FeedWriter;
}

// Opens camera i of the studio; replaceable so tests and the benchmark can inject cameras.
using CameraOpener = std::function<std::unique_ptr<CameraSource>(const StudioConfig&, size_t)>;

class Recorder {
 public:
  Recorder(StudioConfig config, Rig rig, CameraOpener opener = {});
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  // Opens the cameras and starts streaming. Cameras that cannot be opened are reported
  // disconnected and retried; with require_all, the first failure is thrown instead.
  void start(bool require_all);
  void shutdown();  // ends a take in progress, stops every thread and camera

  // Starts a take in `dir` (must not exist yet). max_sets 0: until stopTake().
  void startTake(const std::string& dir, uint32_t max_sets = 0);
  // Ends the take (if one runs) and returns its final info.
  std::optional<TakeInfo> stopTake();
  // Waits until a take ends by itself (max_sets reached or an error); false on timeout.
  bool waitTakeEnded(double timeout_s);
  bool recording() const;
  // Waits until every camera has delivered `frames` frames since start(); false on timeout.
  bool waitStreaming(int frames, double timeout_s);

  // Per-pixel median of the next n frames of every connected camera; stored for later takes
  // under takes_dir/background/ and written into every take that starts afterwards.
  std::vector<std::optional<Image>> captureBackground(int n_frames, double timeout_s);

  // Publishes the newest frames and the plates in shared memory `name` for `mugen-capture
  // monitor` (capture/monitor/feed.h); call after start(). Frames are copied only while a
  // monitor is attached, at the rate it asked for.
  void startMonitorFeed(const std::string& name, gid_t group);

  nlohmann::json status();
  nlohmann::json cameras();
  const StudioConfig& config() const { return config_; }

  // Frame sets assembled but not yet written may hold at most this many bytes of images.
  static constexpr uint64_t kDefaultMaxQueueBytes = uint64_t{2} << 30;
  void setMaxQueueBytes(uint64_t bytes) { max_queue_bytes_ = bytes; }

 private:
  struct Slot;
  void grabLoop(size_t i);
  // The tick schedule: tick g fires at tick_origin_ + g / fps. Camera threads fire their
  // camera's software trigger on every tick (in parallel: a GigE trigger is a round trip);
  // the tick thread gives the sync each set's nominal time.
  void tickLoop();
  void cameraTriggerLoop(size_t i);
  void assembleLoop();
  void writerLoop();
  // Hands sets to the writer; called with enqueue_mutex_ held so sets enter the queue in index
  // order (not mutex_: the encoder is never waited for under the sync's lock).
  void enqueueLocked(std::vector<FrameSet>& sets);
  void endTakeLocked(const std::string& status, const std::string& error);
  void writeSets(std::vector<std::shared_ptr<PendingSet>>& sets);
  void publishTakeLocked();  // copies the writer's counts for status()

  StudioConfig config_;
  Rig rig_;
  CameraOpener opener_;
  std::vector<std::unique_ptr<Slot>> slots_;
  std::atomic<bool> running_{false};
  std::thread trigger_thread_, assemble_thread_, writer_thread_;
  bool ticking_ = false;  // some camera is software-triggered: tickLoop fires the sets' ticks
  std::vector<std::thread> camera_trigger_threads_;
  double tick_origin_ = 0;
  // The take's set 0 (guarded by mutex_). Until a camera's trigger is fired for a tick at or
  // after it, it is provisional: the first tick actually fired for becomes set 0, so a take
  // never begins with sets no camera was asked for (trigger threads stalled past them).
  uint64_t take_first_tick_ = 0;
  bool take_first_fixed_ = true;
  // Fixes set 0 at tick g (with mutex_ held and a take on).
  void fixFirstTickLocked(uint64_t g);

  // Lock order: write_mutex_, enqueue_mutex_, mutex_, queue_mutex_, take_mutex_. Grab and
  // trigger threads take only mutex_, the assembler enqueue_mutex_ with mutex_ (to poll) and
  // then queue_mutex_ and the encoder's; only the writer holds write_mutex_ while it writes,
  // and status() never takes it, so a slow disk holds up neither cameras nor clients.
  mutable std::mutex write_mutex_;  // guards writer_ and the take state below it
  std::mutex enqueue_mutex_;        // held while sets go from the sync to the write queue
  mutable std::mutex mutex_;        // guards sync_ and take_first_tick_
  std::unique_ptr<FrameSync> sync_;
  std::unique_ptr<TakeWriter> writer_;
  std::string take_dir_;
  uint32_t max_sets_ = 0;
  double take_start_s_ = 0;
  uint64_t sets_written_ = 0;
  std::vector<CameraStats> stats_at_start_;
  std::vector<std::optional<Image>> backgrounds_;
  std::unique_ptr<monitor::FeedWriter> feed_;
  std::atomic<monitor::FeedWriter*> feed_ptr_{nullptr};  // what the grab threads offer frames to

  // The write queue (assembler -> writer).
  std::mutex queue_mutex_;
  std::condition_variable queue_cv_;
  std::deque<std::shared_ptr<PendingSet>> queue_;
  std::unique_ptr<FrameEncoder> encoder_;
  FrameEncoding encoding_;
  uint64_t queue_bytes_ = 0;
  uint64_t max_queue_bytes_ = kDefaultMaxQueueBytes;
  std::vector<uint64_t> queue_overflow_;  // frames recorded as missing because the queue was full

  // What status() shows of the take, copied by the writer (guarded by take_mutex_).
  mutable std::mutex take_mutex_;
  std::condition_variable take_cv_;
  bool recording_ = false;
  std::string shown_take_dir_;
  uint64_t shown_sets_written_ = 0;
  std::vector<TakeCamera> shown_cameras_;
  std::string last_error_;
  std::optional<TakeInfo> last_take_;

  // Background capture: frames collected per camera.
  std::mutex bg_mutex_;
  std::condition_variable bg_cv_;
  int bg_wanted_ = 0;
  std::vector<std::vector<Image>> bg_frames_;
};

// Per-pixel median over frames of one camera (same size and format); mono16 sample-wise.
Image medianImage(const std::vector<Image>& frames);

}  // namespace mugen::capture
