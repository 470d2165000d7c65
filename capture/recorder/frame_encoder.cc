#include "capture/recorder/frame_encoder.h"

#include <spdlog/spdlog.h>

#include <chrono>

#include "capture/camera/camera.h"
#include "capture/camera/thread_priority.h"
#include "core/error.h"

namespace mugen::capture {

FrameEncoder::FrameEncoder(FrameEncoding encoding, int threads, double patience_s)
    : encoding_(encoding), patience_s_(patience_s) {
  if (encoding_.codec == FrameCodec::kRaw) threads = 0;
  for (int i = 0; i < threads; ++i) workers_.emplace_back([this] { workLoop(); });
}

FrameEncoder::~FrameEncoder() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  work_cv_.notify_all();
  for (auto& t : workers_) t.join();
}

std::shared_ptr<PendingSet> FrameEncoder::submit(FrameSet set) {
  auto p = std::make_shared<PendingSet>();
  const size_t n = set.frames.size();
  p->set = std::move(set);
  p->encoded.resize(n);
  p->state.assign(n, PendingSet::State::kRaw);
  p->deadline_s = steadySeconds() + patience_s_;
  if (!enabled()) return p;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (size_t i = 0; i < n; ++i)
      if (p->set.frames[i]) {
        p->state[i] = PendingSet::State::kPending;
        jobs_.emplace_back(p, i);
      }
  }
  work_cv_.notify_all();
  return p;
}

std::vector<size_t> FrameEncoder::claim(PendingSet& p) {
  std::unique_lock<std::mutex> lock(mutex_);
  auto all_done = [&] {
    for (auto s : p.state)
      if (s == PendingSet::State::kPending || s == PendingSet::State::kWorking) return false;
    return true;
  };
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(std::max(0.0, p.deadline_s - steadySeconds())));
  done_cv_.wait_until(lock, deadline, all_done);
  // Past the deadline nothing more is waited for: a worker descheduled on a busy host must not
  // hold the writer up.
  std::vector<size_t> in_use;
  for (size_t i = 0; i < p.state.size(); ++i) {
    if (p.state[i] != PendingSet::State::kPending && p.state[i] != PendingSet::State::kWorking) continue;
    if (p.state[i] == PendingSet::State::kWorking) in_use.push_back(i);
    p.state[i] = p.state[i] == PendingSet::State::kWorking ? PendingSet::State::kAbandoned : PendingSet::State::kRaw;
    p.encoded[i] = EncodedFrame{};
    p.encoded[i].raw_fallback = true;
    ++fallback_;
  }
  return in_use;
}

void FrameEncoder::workLoop() {
  nameThisThread("encode");
  // The recorder starts from a raised thread; compression is the work that may fall behind.
  lowerThisThread();
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    work_cv_.wait(lock, [&] { return stop_ || !jobs_.empty(); });
    if (stop_) return;
    // Newest first: when the workers are behind, the oldest frames are the ones the writer is
    // about to take raw, and work on them would be thrown away.
    auto [p, i] = std::move(jobs_.back());
    jobs_.pop_back();
    if (p->state[i] != PendingSet::State::kPending) continue;  // the writer took it raw
    p->state[i] = PendingSet::State::kWorking;
    lock.unlock();
    EncodedFrame e;
    try {
      e = encodeFrame(p->set.frames[i]->image, encoding_);
    } catch (const Error& err) {
      spdlog::warn("frame set {}: {} (stored raw)", p->set.index, err.what());
      e = EncodedFrame{};
    }
    lock.lock();
    if (p->state[i] == PendingSet::State::kAbandoned) continue;  // written raw meanwhile
    ++encoded_;
    raw_bytes_ += p->set.frames[i]->image.data.size();
    stored_bytes_ += e.encoding.codec == FrameCodec::kRaw ? p->set.frames[i]->image.data.size() : e.bytes.size();
    p->encoded[i] = std::move(e);
    p->state[i] = PendingSet::State::kDone;
    done_cv_.notify_all();
  }
}

namespace {

// A counter read under the lock that guards it.
uint64_t readLocked(std::mutex& m, const uint64_t& counter) {
  std::lock_guard<std::mutex> lock(m);
  return counter;
}

}  // namespace

uint64_t FrameEncoder::encodedFrames() const { return readLocked(mutex_, encoded_); }
uint64_t FrameEncoder::fallbackFrames() const { return readLocked(mutex_, fallback_); }
uint64_t FrameEncoder::rawBytes() const { return readLocked(mutex_, raw_bytes_); }
uint64_t FrameEncoder::storedBytes() const { return readLocked(mutex_, stored_bytes_); }

}  // namespace mugen::capture
