// The recorder's compression stage: worker threads that encode the frames of sets waiting in
// the write queue, newest first, while the writer waits for each set at most until its
// deadline. Frames still unstarted then are written raw (the raw fallback), so a machine that
// cannot compress at capture rate stores more bytes but loses no frame. Grab threads never
// touch it; only the assembler (submit) and the writer (claim) do.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "capture/sync/frame_sync.h"
#include "core/take_codec.h"

namespace mugen::capture {

// A frame set in the write queue with its frames' encodings. The images are read-only while
// the set is pending; after claim() the writer owns everything.
struct PendingSet {
  FrameSet set;
  std::vector<EncodedFrame> encoded;  // one per camera
  double deadline_s = 0;              // steady clock: claim() stops waiting here
  // kAbandoned: a worker is still encoding the frame but the writer has taken it raw (and a
  // copy of the image); the worker drops its result.
  enum class State : uint8_t { kPending, kWorking, kDone, kRaw, kAbandoned };
  std::vector<State> state;           // guarded by the encoder's mutex
};

class FrameEncoder {
 public:
  // threads 0: no workers (every frame raw). patience_s: how long claim() waits after submit.
  FrameEncoder(FrameEncoding encoding, int threads, double patience_s);
  ~FrameEncoder();
  FrameEncoder(const FrameEncoder&) = delete;
  FrameEncoder& operator=(const FrameEncoder&) = delete;

  // Queues the set's frames for encoding (non-blocking).
  std::shared_ptr<PendingSet> submit(FrameSet set);
  // Waits until every frame of p is encoded or p's deadline passes; every frame not encoded
  // by then becomes a raw fallback. Returns the frames a worker is still reading: the caller
  // must copy those images, not move them (the worker's job keeps the set alive).
  std::vector<size_t> claim(PendingSet& p);

  bool enabled() const { return !workers_.empty(); }
  uint64_t encodedFrames() const;
  uint64_t fallbackFrames() const;
  uint64_t rawBytes() const;      // of the frames encoded
  uint64_t storedBytes() const;   // what those encoded to
  int threads() const { return static_cast<int>(workers_.size()); }

 private:
  void workLoop();

  FrameEncoding encoding_;
  double patience_s_;
  mutable std::mutex mutex_;
  std::condition_variable work_cv_, done_cv_;
  std::deque<std::pair<std::shared_ptr<PendingSet>, size_t>> jobs_;
  bool stop_ = false;
  uint64_t encoded_ = 0, fallback_ = 0, raw_bytes_ = 0, stored_bytes_ = 0;
  std::vector<std::thread> workers_;
};

}  // namespace mugen::capture
