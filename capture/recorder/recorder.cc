#include "capture/recorder/recorder.h"

#include <spdlog/spdlog.h>
#include <sys/statvfs.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>

#include "capture/camera/open_camera.h"
#include "capture/camera/thread_priority.h"
#include "capture/monitor/feed.h"
#include "core/error.h"

namespace fs = std::filesystem;

namespace mugen::capture {

namespace {
void sleepFor(double s) { std::this_thread::sleep_for(std::chrono::duration<double>(s)); }
constexpr double kPatienceS = 0.5;  // how long a set waits for a late camera
}  // namespace

struct Recorder::Slot {
  size_t index = 0;
  std::mutex mutex;  // guards cam (replaced on reconnect) and error
  std::unique_ptr<CameraSource> cam;
  std::atomic<bool> connected{false};
  std::string error;
  std::thread thread;
  double last_attempt = -1e9;
  // Remembered from the last time the camera was open, so a take can name it while it is away.
  int width = 0, height = 0;
  PixelFormat format = PixelFormat::kMono8;
  std::string serial;
  std::atomic<uint64_t> frames{0};
  uint64_t reconnects = 0;
  // Frame rate over the last second.
  std::mutex rate_mutex;
  double rate_window_start = 0;
  uint64_t rate_window_frames = 0;
  double fps = 0;
  CameraStats last_stats;
};

Recorder::Recorder(StudioConfig config, Rig rig, CameraOpener opener)
    : config_(std::move(config)), rig_(std::move(rig)), opener_(std::move(opener)) {
  if (!opener_) opener_ = [](const StudioConfig& s, size_t i) { return openCamera(s, i); };
  MUGEN_CHECK(parseFrameEncoding(config_.codec, &encoding_), config_.path + ": codec",
              "unknown frame codec \"" << config_.codec << "\"");
  const int threads = config_.codec_threads > 0 ? config_.codec_threads
                                                : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  encoder_ = std::make_unique<FrameEncoder>(encoding_, threads, config_.codec_patience_s);
  for (size_t i = 0; i < config_.cameras.size(); ++i) {
    auto s = std::make_unique<Slot>();
    s->index = i;
    s->width = config_.cameras[i].width;
    s->height = config_.cameras[i].height;
    s->format = config_.cameras[i].pixel_format;
    const auto& c = config_.cameras[i];
    s->serial = !c.address.empty() ? c.address : !c.serial.empty() ? c.serial : !c.device_id.empty() ? c.device_id : c.device;
    slots_.push_back(std::move(s));
  }
  backgrounds_.resize(slots_.size());
  bg_frames_.resize(slots_.size());
  // Plates captured earlier for this studio.
  for (size_t i = 0; i < slots_.size(); ++i) {
    const fs::path p = fs::path(config_.takes_dir) / "background" / (config_.cameras[i].name + ".png");
    (void)p;  // loaded lazily by captureBackground(); takes get plates captured in this session
  }
}

Recorder::~Recorder() { shutdown(); }

void Recorder::startMonitorFeed(const std::string& name, gid_t group) {
  std::vector<monitor::FeedCamera> cams;
  for (size_t i = 0; i < slots_.size(); ++i) {
    std::lock_guard<std::mutex> lock(slots_[i]->mutex);
    cams.push_back({config_.cameras[i].name, slots_[i]->width, slots_[i]->height, slots_[i]->format});
  }
  std::lock_guard<std::mutex> wl(write_mutex_);
  MUGEN_CHECK(!feed_, "monitor feed", "already started");
  feed_ = std::make_unique<monitor::FeedWriter>(name, cams, group);
  for (size_t i = 0; i < backgrounds_.size(); ++i)
    if (backgrounds_[i]) feed_->setPlate(i, *backgrounds_[i]);
  feed_ptr_.store(feed_.get(), std::memory_order_release);
}

void Recorder::start(bool require_all) {
  if (running_) return;
  // Aravis starts its own threads (heartbeat, receive) while a camera opens; they inherit the
  // opening thread's scheduling, so the cameras open from a raised thread.
  struct Raised {
    bool on;
    explicit Raised(bool r) : on(r) {
      if (on) raiseThisThread(10);
    }
    ~Raised() {
      if (on) lowerThisThread();
    }
  } raised(config_.realtime);
  for (auto& s : slots_) {
    try {
      auto cam = opener_(config_, s->index);
      cam->start();
      s->width = cam->width();
      s->height = cam->height();
      s->format = cam->format();
      s->serial = cam->serial();
      s->cam = std::move(cam);
      s->connected = true;
    } catch (const Error& e) {
      if (require_all) {
        for (auto& o : slots_) o->cam.reset();
        throw;
      }
      spdlog::warn("{} (will retry every {} s)", e.what(), config_.reconnect_interval_s);
      s->error = e.what();
      s->last_attempt = steadySeconds();
    }
  }
  running_ = true;
  tick_origin_ = steadySeconds();
  for (auto& s : slots_) s->thread = std::thread([this, i = s->index] { grabLoop(i); });
  bool any_soft = false;
  for (size_t i = 0; i < config_.cameras.size(); ++i)
    if (config_.cameras[i].trigger == Trigger::kSoftware) {
      any_soft = true;
      camera_trigger_threads_.emplace_back([this, i] { cameraTriggerLoop(i); });
    }
  ticking_ = any_soft;
  if (ticking_) trigger_thread_ = std::thread([this] { tickLoop(); });
  assemble_thread_ = std::thread([this] { assembleLoop(); });
  writer_thread_ = std::thread([this] { writerLoop(); });
}

void Recorder::shutdown() {
  if (!running_) return;
  stopTake();
  running_ = false;
  bg_cv_.notify_all();
  if (trigger_thread_.joinable()) trigger_thread_.join();
  for (auto& t : camera_trigger_threads_) t.join();
  camera_trigger_threads_.clear();
  if (assemble_thread_.joinable()) assemble_thread_.join();
  queue_cv_.notify_all();
  if (writer_thread_.joinable()) writer_thread_.join();
  for (auto& s : slots_) {
    if (s->thread.joinable()) s->thread.join();
    std::lock_guard<std::mutex> lock(s->mutex);
    if (s->cam) {
      try {
        s->cam->stop();
      } catch (const Error& e) {
        spdlog::warn("{}", e.what());
      }
      s->cam.reset();
    }
  }
}

void Recorder::grabLoop(size_t i) {
  Slot& s = *slots_[i];
  nameThisThread("grab-" + config_.cameras[i].name);
  if (config_.realtime) raiseThisThread(10);
  while (running_) {
    if (!s.connected) {
      const double now = steadySeconds();
      if (now - s.last_attempt < config_.reconnect_interval_s) {
        sleepFor(0.05);
        continue;
      }
      s.last_attempt = now;
      try {
        auto cam = opener_(config_, i);
        cam->start();
        std::lock_guard<std::mutex> lock(s.mutex);
        s.width = cam->width();
        s.height = cam->height();
        s.format = cam->format();
        s.cam = std::move(cam);
        s.error.clear();
        s.connected = true;
        ++s.reconnects;
        spdlog::info("camera {} is back", config_.cameras[i].name);
      } catch (const Error& e) {
        std::lock_guard<std::mutex> lock(s.mutex);
        s.error = e.what();
      }
      continue;
    }
    try {
      auto f = s.cam->grab(0.2);
      if (!f) continue;
      ++s.frames;
      {
        std::lock_guard<std::mutex> lock(s.rate_mutex);
        ++s.rate_window_frames;
        const double now = f->host_time_s;
        if (s.rate_window_start == 0) s.rate_window_start = now;
        if (now - s.rate_window_start >= 1.0) {
          s.fps = s.rate_window_frames / (now - s.rate_window_start);
          s.rate_window_start = now;
          s.rate_window_frames = 0;
        }
      }
      {
        std::lock_guard<std::mutex> lock(bg_mutex_);
        if (bg_wanted_ > 0 && static_cast<int>(bg_frames_[i].size()) < bg_wanted_) {
          bg_frames_[i].push_back(f->image);
          bg_cv_.notify_all();
        }
      }
      if (auto* feed = feed_ptr_.load(std::memory_order_acquire)) feed->offer(i, f->image, s.frames, f->host_time_s);
      std::lock_guard<std::mutex> lock(mutex_);
      if (sync_) sync_->push(i, std::move(*f));
    } catch (const Error& e) {
      spdlog::warn("{}: reconnecting", e.what());
      std::lock_guard<std::mutex> lock(s.mutex);
      s.error = e.what();
      s.connected = false;
      s.last_attempt = steadySeconds();
      try {
        s.cam->stop();
      } catch (...) {
      }
      s.cam.reset();
    }
  }
}

namespace {
// Sleeps until tick g of the schedule; returns false when the recorder stops meanwhile. A tick
// that is already more than a period late is skipped (the machine stalled): no bursts.
bool waitTick(const std::atomic<bool>& running, double origin, double period, uint64_t* g) {
  for (;;) {
    if (!running) return false;
    const double when = origin + static_cast<double>(*g) * period;
    const double now = steadySeconds();
    if (now - when > period) {
      *g = static_cast<uint64_t>((now - origin) / period) + 1;
      continue;
    }
    if (when > now) sleepFor(std::min(when - now, 0.1));
    if (steadySeconds() >= when) return true;
  }
}
}  // namespace

void Recorder::tickLoop() {
  nameThisThread("tick");
  if (config_.realtime) raiseThisThread(10);
  const double period = 1.0 / config_.fps;
  uint64_t g = static_cast<uint64_t>((steadySeconds() - tick_origin_) / period) + 1;
  // No camera fired for this long after the provisional set 0 (none connected, or every
  // trigger thread stalled): the take starts at the tick thread's tick.
  const auto give_up = static_cast<uint64_t>(std::ceil(kPatienceS * config_.fps));
  while (waitTick(running_, tick_origin_, period, &g)) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (sync_ && !take_first_fixed_ && g >= take_first_tick_ + give_up) fixFirstTickLocked(g);
      if (sync_ && take_first_fixed_ && g >= take_first_tick_)
        sync_->addTrigger(static_cast<uint32_t>(g - take_first_tick_), tick_origin_ + g * period);
    }
    ++g;
  }
}

void Recorder::fixFirstTickLocked(uint64_t g) {
  if (g != take_first_tick_) {
    spdlog::info("take: set 0 is {} ticks after the planned one (no trigger was fired before it)",
                 g - take_first_tick_);
    take_first_tick_ = g;
    sync_->restartTriggers(tick_origin_ + static_cast<double>(g) / config_.fps);
  }
  take_first_fixed_ = true;
}

void Recorder::cameraTriggerLoop(size_t i) {
  nameThisThread("trig-" + config_.cameras[i].name);
  if (config_.realtime) raiseThisThread(15);
  const double period = 1.0 / config_.fps;
  Slot& s = *slots_[i];
  uint64_t g = static_cast<uint64_t>((steadySeconds() - tick_origin_) / period) + 1;
  for (uint64_t want = g; waitTick(running_, tick_origin_, period, &g); want = ++g) {
    if (s.connected && config_.cameras[i].trigger == Trigger::kSoftware) {
      // Registered before firing: a fast camera's frame can arrive before the call returns.
      {
        std::lock_guard<std::mutex> sl(mutex_);
        if (sync_ && !take_first_fixed_ && g >= take_first_tick_) fixFirstTickLocked(g);
        if (sync_ && take_first_fixed_ && g >= take_first_tick_) {
          // Ticks of the take this thread was too late for (stalled, e.g. in a slow trigger
          // round trip): those sets lack the camera, and the sync counts them as dropped.
          for (uint64_t t = std::max(want, take_first_tick_); t < g; ++t)
            sync_->skipCameraTrigger(i, static_cast<uint32_t>(t - take_first_tick_));
          sync_->addCameraTrigger(i, static_cast<uint32_t>(g - take_first_tick_), steadySeconds());
        }
      }
      std::lock_guard<std::mutex> lock(s.mutex);
      if (s.cam) {
        try {
          s.cam->softwareTrigger();
        } catch (const Error& e) {
          spdlog::warn("{}", e.what());
        }
      }
    }
  }
}

void Recorder::writeSets(std::vector<std::shared_ptr<PendingSet>>& sets) {
  // Called with write_mutex_ held.
  if (!writer_) return;
  for (auto& p : sets) {
    FrameSet& set = p->set;
    if (max_sets_ && set.index >= max_sets_) break;
    const std::vector<size_t> in_use = encoder_->claim(*p);
    std::vector<std::optional<Image>> images(slots_.size());
    std::vector<EncodedFrame> encoded(slots_.size());
    const auto& cams = writer_->info().cameras;
    for (size_t i = 0; i < slots_.size(); ++i) {
      if (!set.frames[i]) continue;
      Image& img = set.frames[i]->image;
      if (img.width != cams[i].width || img.height != cams[i].height || img.format != cams[i].format) {
        writer_->countDropped(i, 1);  // a camera that came back with other settings
        continue;
      }
      // A frame a worker still reads is copied; the worker's job keeps the original alive.
      if (std::find(in_use.begin(), in_use.end(), i) != in_use.end())
        images[i] = img;
      else
        images[i] = std::move(img);
      encoded[i] = std::move(p->encoded[i]);
    }
    try {
      writer_->writeSet(set.index, set.time_s - take_start_s_, images, encoded);
      ++sets_written_;
    } catch (const Error& e) {
      spdlog::error("take {} ends: {}", take_dir_, e.what());
      endTakeLocked("aborted", e.what());
      return;
    }
    if (max_sets_ && sets_written_ >= max_sets_) {
      endTakeLocked("complete", "");
      return;
    }
  }
  publishTakeLocked();
}

void Recorder::publishTakeLocked() {
  std::lock_guard<std::mutex> lock(take_mutex_);
  shown_sets_written_ = sets_written_;
  if (writer_) shown_cameras_ = writer_->info().cameras;
}

void Recorder::enqueueLocked(std::vector<FrameSet>& sets) {
  if (sets.empty()) return;
  {
    std::lock_guard<std::mutex> lock(queue_mutex_);
    for (auto& set : sets) {
      uint64_t bytes = 0;
      for (const auto& f : set.frames)
        if (f) bytes += f->image.data.size();
      if (queue_bytes_ + bytes > max_queue_bytes_) {
        // The disk has been slower than the cameras for longer than the queue covers: the set
        // is recorded as missing (incomplete, its frames counted as dropped), never skipped.
        for (size_t i = 0; i < set.frames.size(); ++i)
          if (set.frames[i]) {
            set.frames[i].reset();
            ++queue_overflow_[i];
          }
        bytes = 0;
      }
      queue_bytes_ += bytes;
      queue_.push_back(encoder_->submit(std::move(set)));
    }
  }
  queue_cv_.notify_one();
}

void Recorder::assembleLoop() {
  nameThisThread("assemble");
  if (config_.realtime) raiseThisThread(5);
  while (running_) {
    sleepFor(0.005);
    // The sync's lock is held only while polling: handing sets to the encoder waits for its
    // workers' lock, and a worker (ordinary priority) preempted while holding it would stall
    // the trigger and grab threads behind the sync's lock for as long as a busy host keeps it
    // off the processor (seen at load 25: every camera's trigger skipping 2-3 ticks at once).
    std::lock_guard<std::mutex> el(enqueue_mutex_);
    std::vector<FrameSet> sets;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!sync_) continue;
      sets = sync_->poll(steadySeconds());
    }
    enqueueLocked(sets);
  }
}

namespace {
uint64_t setBytes(const PendingSet& p) {
  uint64_t b = 0;
  for (const auto& f : p.set.frames)
    if (f) b += f->image.data.size();
  return b;
}
}  // namespace

void Recorder::writerLoop() {
  nameThisThread("writer");
  // Above every ordinary process but below all the frame handling: its work is bounded by what
  // the cameras deliver, and on a busy host an ordinary writer falls behind for good.
  if (config_.realtime) raiseThisThread(1);
  while (running_) {
    {
      std::unique_lock<std::mutex> q(queue_mutex_);
      queue_cv_.wait_for(q, std::chrono::milliseconds(100), [&] { return !queue_.empty() || !running_; });
      if (queue_.empty()) continue;
    }
    // Sets leave the queue only under write_mutex_, so stopTake() (which drains it under the
    // same lock) can never write a later set before an earlier one.
    std::lock_guard<std::mutex> wl(write_mutex_);
    for (;;) {
      std::vector<std::shared_ptr<PendingSet>> one(1);
      {
        std::lock_guard<std::mutex> q(queue_mutex_);
        if (queue_.empty()) break;
        one[0] = std::move(queue_.front());
        queue_.pop_front();
        queue_bytes_ -= setBytes(*one[0]);
      }
      writeSets(one);
    }
  }
}

void Recorder::endTakeLocked(const std::string& status, const std::string& error) {
  if (!writer_) return;
  std::unique_ptr<FrameSync> sync;
  {
    std::lock_guard<std::mutex> el(enqueue_mutex_);
    std::lock_guard<std::mutex> lock(mutex_);
    sync = std::move(sync_);
    // Whatever is still queued belongs to this take but will not be written (an error ended it,
    // or max_sets was reached): it goes with the take as dropped.
    std::lock_guard<std::mutex> q(queue_mutex_);
    for (const auto& p : queue_)
      if (!max_sets_ || p->set.index < max_sets_)
        for (size_t i = 0; i < p->set.frames.size(); ++i)
          if (p->set.frames[i]) writer_->countDropped(i, 1);
    queue_.clear();
    queue_bytes_ = 0;
    for (size_t i = 0; i < queue_overflow_.size(); ++i) writer_->countDropped(i, queue_overflow_[i]);
    queue_overflow_.assign(slots_.size(), 0);
  }
  std::vector<CameraStats> at_start;
  {
    std::lock_guard<std::mutex> lock(take_mutex_);
    at_start = stats_at_start_;
  }
  if (sync) {
    for (size_t i = 0; i < slots_.size(); ++i) {
      uint64_t lost = sync->dropped(i);
      if (lost) {
        const auto& why = sync->dropReasons(i);
        spdlog::warn("take {}: camera {}: {} frames lost ({} outside every window, {} after their set "
                     "was final, {} a second frame for a set, {} never triggered: its trigger thread was "
                     "stalled past the tick)",
                     take_dir_, config_.cameras[i].name, lost, why.unplaced, why.late, why.duplicate,
                     why.untriggered);
      }
      std::lock_guard<std::mutex> lock(slots_[i]->mutex);
      if (slots_[i]->cam && i < at_start.size()) {
        const CameraStats now = slots_[i]->cam->stats();
        const CameraStats& was = at_start[i];
        lost += (now.failures - std::min(now.failures, was.failures)) +
                (now.underruns - std::min(now.underruns, was.underruns));
      }
      writer_->countDropped(i, lost);
    }
  }
  std::string finish_error;
  try {
    writer_->finish(status, error);
  } catch (const Error& e) {
    // take.json could not be written (disk full, folder gone): the frames stay recoverable.
    finish_error = std::string(e.what()) + " (run `mugen-capture recover " + take_dir_ + "`)";
  }
  {
    std::lock_guard<std::mutex> lock(take_mutex_);
    last_take_ = writer_->info();
    last_error_ = !error.empty() ? error : !last_take_->error.empty() ? last_take_->error : finish_error;
    recording_ = false;
    shown_sets_written_ = sets_written_;
    shown_cameras_.clear();
  }
  writer_.reset();
  take_cv_.notify_all();
}

void Recorder::startTake(const std::string& dir, uint32_t max_sets) {
  std::lock_guard<std::mutex> wl(write_mutex_);
  MUGEN_CHECK(!writer_, dir, "a take is already being recorded (" << take_dir_ << ")");
  MUGEN_CHECK(!fs::exists(fs::path(dir) / "take.json") && !fs::exists(fs::path(dir) / "frames"), dir,
              "already holds a take");
  TakeInfo info;
  info.source = config_.cameras[0].backend;
  info.fps = config_.fps;
  std::vector<CameraStats> at_start(slots_.size());
  for (size_t i = 0; i < slots_.size(); ++i) {
    Slot& s = *slots_[i];
    std::lock_guard<std::mutex> sl(s.mutex);
    MUGEN_CHECK(s.width > 0 && s.height > 0, "camera " + config_.cameras[i].name,
                "is not connected and its image size is not in the studio config: " << s.error);
    TakeCamera c;
    c.name = config_.cameras[i].name;
    c.serial = s.serial;
    c.width = s.width;
    c.height = s.height;
    c.format = s.format;
    info.cameras.push_back(c);
    if (s.cam) at_start[i] = s.cam->stats();
  }
  TakeWriterOptions opt;
  opt.fsync_interval_s = config_.fsync_interval_s;
  opt.background_sync = true;
  opt.encoding = encoding_;
  writer_ = std::make_unique<TakeWriter>(dir, rig_, info, opt);
  for (size_t i = 0; i < slots_.size(); ++i)
    if (backgrounds_[i] && backgrounds_[i]->width == info.cameras[i].width &&
        backgrounds_[i]->height == info.cameras[i].height && backgrounds_[i]->format == info.cameras[i].format)
      writer_->writeBackground(i, *backgrounds_[i]);
  take_start_s_ = steadySeconds();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    sync_ = std::make_unique<FrameSync>(slots_.size(), config_.sync, config_.fps, config_.tolerance(), kPatienceS);
    for (size_t i = 0; i < slots_.size(); ++i)
      if (config_.cameras[i].trigger == Trigger::kSoftware) sync_->expectCameraTriggers(i);
    // Set 0 is at the earliest the next tick but one, taken from the clock under the lock the
    // trigger threads register under, so no camera thread is already past it however long
    // this thread waited for the lock. It becomes final when a trigger is fired for it or a
    // later tick (see take_first_tick_).
    take_first_tick_ = static_cast<uint64_t>((steadySeconds() - tick_origin_) * config_.fps) + 2;
    take_first_fixed_ = !ticking_;  // ticking: some camera is software-triggered
    if (ticking_) {
      // Known now, before the tick thread gets to it: a frame that comes first is measured
      // against set 0's time instead of opening a grid of its own.
      sync_->addTrigger(0, tick_origin_ + take_first_tick_ * (1.0 / config_.fps));  // as tickLoop has it
    } else {
      // Free-running or externally triggered: frames pushed from now on are the take's
      // (taken under the lock the grab threads push under).
      sync_->startAt(steadySeconds());
    }
    std::lock_guard<std::mutex> q(queue_mutex_);
    queue_overflow_.assign(slots_.size(), 0);
  }
  take_dir_ = dir;
  max_sets_ = max_sets;
  sets_written_ = 0;
  {
    std::lock_guard<std::mutex> lock(take_mutex_);
    stats_at_start_ = std::move(at_start);
    recording_ = true;
    shown_take_dir_ = dir;
    shown_sets_written_ = 0;
    shown_cameras_ = writer_->info().cameras;
    last_error_.clear();
    last_take_.reset();
  }
  spdlog::info("take {} started ({} cameras)", dir, slots_.size());
}

std::optional<TakeInfo> Recorder::stopTake() {
  // The take ends at the current tick; the sets in flight get the usual patience to complete
  // before the rest is flushed, so a stop does not leave a tail of incomplete sets.
  bool wait = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (sync_) {
      const double period = 1.0 / config_.fps;
      const auto tick = static_cast<uint64_t>((steadySeconds() - tick_origin_) / period);
      uint32_t last = tick > take_first_tick_ ? static_cast<uint32_t>(tick - take_first_tick_) : 0;
      if (max_sets_) last = std::min(last, max_sets_ - 1);
      sync_->setLast(last);
      wait = true;
    }
  }
  const double until = steadySeconds() + kPatienceS + 0.1;
  while (wait && steadySeconds() < until) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!sync_ || sync_->done()) break;
    }
    sleepFor(0.01);
  }
  std::lock_guard<std::mutex> wl(write_mutex_);
  std::vector<std::shared_ptr<PendingSet>> sets;
  {
    std::lock_guard<std::mutex> el(enqueue_mutex_);
    std::vector<FrameSet> rest;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (sync_) rest = sync_->flush();
    }
    enqueueLocked(rest);
    std::lock_guard<std::mutex> q(queue_mutex_);
    for (auto& s : queue_) sets.push_back(std::move(s));
    queue_.clear();
    queue_bytes_ = 0;
  }
  if (writer_) writeSets(sets);
  if (writer_) endTakeLocked("complete", "");
  std::lock_guard<std::mutex> lock(take_mutex_);
  return last_take_;
}

bool Recorder::waitTakeEnded(double timeout_s) {
  std::unique_lock<std::mutex> lock(take_mutex_);
  return take_cv_.wait_for(lock, std::chrono::duration<double>(timeout_s), [&] { return !recording_; });
}

bool Recorder::recording() const {
  std::lock_guard<std::mutex> lock(take_mutex_);
  return recording_;
}

bool Recorder::waitStreaming(int frames, double timeout_s) {
  std::vector<uint64_t> base;
  for (auto& s : slots_) base.push_back(s->frames.load());
  const double deadline = steadySeconds() + timeout_s;
  while (steadySeconds() < deadline) {
    bool all = true;
    for (size_t i = 0; i < slots_.size(); ++i) all = all && slots_[i]->frames.load() >= base[i] + frames;
    if (all) return true;
    sleepFor(0.01);
  }
  return false;
}

std::vector<std::optional<Image>> Recorder::captureBackground(int n, double timeout_s) {
  MUGEN_CHECK(n >= 1 && n <= 1000, "background", "frame count must be 1..1000, got " << n);
  {
    std::lock_guard<std::mutex> lock(bg_mutex_);
    for (auto& v : bg_frames_) v.clear();
    bg_wanted_ = n;
  }
  const double deadline = steadySeconds() + timeout_s;
  std::unique_lock<std::mutex> lock(bg_mutex_);
  bg_cv_.wait_for(lock, std::chrono::duration<double>(timeout_s), [&] {
    if (!running_) return true;
    for (size_t i = 0; i < slots_.size(); ++i)
      if (slots_[i]->connected && static_cast<int>(bg_frames_[i].size()) < n) return false;
    return true;
  });
  (void)deadline;
  bg_wanted_ = 0;
  std::vector<std::optional<Image>> out(slots_.size());
  for (size_t i = 0; i < slots_.size(); ++i)
    if (static_cast<int>(bg_frames_[i].size()) >= n) out[i] = medianImage(bg_frames_[i]);
  for (auto& v : bg_frames_) v.clear();
  lock.unlock();
  std::error_code ec;
  fs::create_directories(fs::path(config_.takes_dir) / "background", ec);
  {
    std::lock_guard<std::mutex> tl(write_mutex_);
    for (size_t i = 0; i < out.size(); ++i)
      if (out[i]) {
        backgrounds_[i] = out[i];
        if (feed_) feed_->setPlate(i, *out[i]);
      }
  }
  return out;
}

Image medianImage(const std::vector<Image>& frames) {
  MUGEN_CHECK(!frames.empty(), "background", "no frames");
  const Image& f0 = frames[0];
  for (const auto& f : frames)
    MUGEN_CHECK(f.width == f0.width && f.height == f0.height && f.format == f0.format &&
                    f.data.size() == f0.data.size(),
                "background", "frames differ in size or format");
  Image out = f0;
  const size_t n = frames.size();
  if (f0.format == PixelFormat::kMono16) {
    std::vector<uint16_t> v(n);
    for (size_t p = 0; p + 1 < f0.data.size(); p += 2) {
      for (size_t k = 0; k < n; ++k) v[k] = static_cast<uint16_t>(frames[k].data[p] | (frames[k].data[p + 1] << 8));
      std::nth_element(v.begin(), v.begin() + n / 2, v.end());
      out.data[p] = static_cast<uint8_t>(v[n / 2] & 0xFF);
      out.data[p + 1] = static_cast<uint8_t>(v[n / 2] >> 8);
    }
    return out;
  }
  std::vector<uint8_t> v(n);
  for (size_t p = 0; p < f0.data.size(); ++p) {
    for (size_t k = 0; k < n; ++k) v[k] = frames[k].data[p];
    std::nth_element(v.begin(), v.begin() + n / 2, v.end());
    out.data[p] = v[n / 2];
  }
  return out;
}

nlohmann::json Recorder::cameras() {
  nlohmann::json arr = nlohmann::json::array();
  for (size_t i = 0; i < slots_.size(); ++i) {
    Slot& s = *slots_[i];
    std::lock_guard<std::mutex> lock(s.mutex);
    arr.push_back({{"name", config_.cameras[i].name},
                   {"backend", config_.cameras[i].backend},
                   {"serial", s.serial},
                   {"connected", s.connected.load()},
                   {"width", s.width},
                   {"height", s.height},
                   {"pixel_format", pixelFormatName(s.format)},
                   {"error", s.error}});
  }
  return arr;
}

nlohmann::json Recorder::status() {
  // Never takes write_mutex_: the writer may be inside a slow write.
  nlohmann::json j;
  nlohmann::json cams = nlohmann::json::array();
  uint64_t bytes_per_set = 0;
  std::vector<TakeCamera> take_cams;
  std::vector<CameraStats> at_start;
  bool recording = false;
  {
    std::lock_guard<std::mutex> lock(take_mutex_);
    recording = recording_;
    j["recording"] = recording_;
    j["take"] = recording_ ? shown_take_dir_ : std::string();
    j["sets_written"] = shown_sets_written_;
    j["error"] = last_error_;
    if (last_take_) {
      j["last_take"] = {{"status", last_take_->status},
                        {"error", last_take_->error},
                        {"frame_count", last_take_->frame_count},
                        {"dropped_sets", last_take_->dropped_sets},
                        {"incomplete_sets", last_take_->incomplete_sets.size()}};
    }
    take_cams = shown_cameras_;
    at_start = stats_at_start_;
  }
  std::vector<uint64_t> sync_dropped(slots_.size(), 0);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (sync_)
      for (size_t i = 0; i < slots_.size(); ++i) sync_dropped[i] = sync_->dropped(i);
    std::lock_guard<std::mutex> q(queue_mutex_);
    j["write_queue_sets"] = queue_.size();
    j["write_queue_bytes"] = queue_bytes_;
    if (recording)
      for (size_t i = 0; i < slots_.size() && i < queue_overflow_.size(); ++i) sync_dropped[i] += queue_overflow_[i];
  }
  for (size_t i = 0; i < slots_.size(); ++i) {
    Slot& s = *slots_[i];
    nlohmann::json c;
    c["name"] = config_.cameras[i].name;
    c["serial"] = s.serial;
    c["connected"] = s.connected.load();
    {
      std::lock_guard<std::mutex> rl(s.rate_mutex);
      const double since = steadySeconds() - s.rate_window_start;
      c["fps"] = since > 2.0 ? 0.0 : s.fps;  // a silent camera has no rate
    }
    c["frames"] = s.frames.load();
    uint64_t dropped = sync_dropped[i];
    {
      std::lock_guard<std::mutex> sl(s.mutex);
      if (s.cam) {
        const CameraStats st = s.cam->stats();
        c["stream_failures"] = st.failures;
        c["stream_underruns"] = st.underruns;
        if (recording && i < at_start.size())
          dropped += (st.failures - std::min(st.failures, at_start[i].failures)) +
                     (st.underruns - std::min(st.underruns, at_start[i].underruns));
        if (std::isfinite(st.temperature_c)) c["temperature_c"] = st.temperature_c;
      }
      c["error"] = s.error;
      c["reconnects"] = s.reconnects;
      bytes_per_set += static_cast<uint64_t>(s.width) * s.height * bytesPerPixel(s.format);
    }
    if (recording && i < take_cams.size()) {
      const auto& tc = take_cams[i];
      c["take_frames"] = tc.frames_recorded;
      c["take_incomplete"] = tc.incomplete;
      c["take_dropped"] = tc.dropped + dropped;
      c["take_raw_fallback"] = tc.raw_fallback;
    }
    cams.push_back(c);
  }
  j["cameras"] = cams;
  {
    // Since the recorder started: frames the workers encoded, their ratio, and frames the
    // writer stored raw because the workers had not got to them in time.
    const uint64_t raw = encoder_->rawBytes(), stored = encoder_->storedBytes();
    j["codec"] = {{"name", frameEncodingName(encoding_)},
                  {"threads", encoder_->threads()},
                  {"encoded_frames", encoder_->encodedFrames()},
                  {"raw_fallback_frames", encoder_->fallbackFrames()},
                  {"ratio", raw > 0 ? static_cast<double>(stored) / static_cast<double>(raw) : 1.0}};
    uint64_t take_fallback = 0;
    for (const auto& tc : take_cams) take_fallback += tc.raw_fallback;
    if (recording) j["take_raw_fallback_frames"] = take_fallback;
  }
  std::error_code ec;
  fs::path dir = config_.takes_dir;
  while (!dir.empty() && !fs::exists(dir, ec)) dir = dir.parent_path();
  struct statvfs vfs {};
  if (!dir.empty() && ::statvfs(dir.c_str(), &vfs) == 0) {
    const double free_bytes = static_cast<double>(vfs.f_bavail) * vfs.f_frsize;
    j["free_disk_bytes"] = free_bytes;
    const double rate = bytes_per_set * config_.fps;
    j["recording_minutes_left"] = rate > 0 ? free_bytes / rate / 60.0 : 0.0;
  }
  return j;
}

}  // namespace mugen::capture
