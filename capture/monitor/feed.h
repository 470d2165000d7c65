// The monitor feed: the daemon's latest camera frames and background plates in a POSIX
// shared-memory segment, for `mugen-capture monitor`. The daemon's grab threads copy a frame in
// only while a monitor is attached (it beats a heartbeat in the segment) and no more often than
// the monitor asked for; they never wait for it. Each camera has two frame slots written under a
// sequence counter (odd while a copy is in progress), so a reader that overlapped a write sees it
// and tries again; frames the monitor did not read are simply overwritten, never held back.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <sys/types.h>
#include <vector>

#include "core/image.h"

namespace mugen::capture::monitor {

// What the daemon sizes a camera's slots for (a frame that does not fit is not fed).
struct FeedCamera {
  std::string name;
  int width = 0, height = 0;
  PixelFormat format = PixelFormat::kMono8;
};

struct FeedFrame {
  Image image;
  uint64_t frame_count = 0;  // frames the camera delivered since the daemon started
  double host_time_s = 0;    // steady clock, as CameraFrame::host_time_s
};

// Daemon side. Creates (and on destruction unlinks) the segment `name` ("/mugen-monitor-PID").
class FeedWriter {
 public:
  FeedWriter(const std::string& name, const std::vector<FeedCamera>& cameras, gid_t group);
  ~FeedWriter();
  FeedWriter(const FeedWriter&) = delete;
  FeedWriter& operator=(const FeedWriter&) = delete;
  const std::string& name() const { return name_; }

  // Called by camera i's grab thread for every frame: returns at once unless a monitor is
  // attached and its period has passed since the camera's last copy. Lock-free.
  void offer(size_t camera, const Image& img, uint64_t frame_count, double host_time_s);
  void setPlate(size_t camera, const Image& img);  // the background plate (after `background`)
  uint64_t framesFed() const;

 private:
  std::string name_;
  void* base_ = nullptr;
  size_t bytes_ = 0;
};

// Monitor side: maps the segment read-write (for the heartbeat).
class FeedReader {
 public:
  explicit FeedReader(const std::string& name);  // throws mugen::Error naming the segment
  ~FeedReader();
  FeedReader(const FeedReader&) = delete;
  FeedReader& operator=(const FeedReader&) = delete;

  size_t cameraCount() const;
  FeedCamera camera(size_t i) const;
  // Keeps the daemon feeding for the next 2 s at most one frame per `period_s` per camera.
  void heartbeat(double period_s);
  // Camera i's newest frame into *out (its buffer reused) when it is newer than `after_count`;
  // false otherwise.
  bool latest(size_t i, uint64_t after_count, FeedFrame* out) const;
  std::optional<Image> plate(size_t i, uint64_t* version) const;  // version bumps on each new plate
  // Camera i's newest frame, when newer than `after_count`, handed to `use` in place (no copy);
  // true when the daemon did not overwrite it meanwhile (else what `use` made of it is to be
  // thrown away).
  using FrameUse = std::function<void(const uint8_t* data, int width, int height, PixelFormat format, uint64_t count)>;
  bool useLatest(size_t i, uint64_t after_count, const FrameUse& use) const;

 private:
  std::string name_;
  void* base_ = nullptr;
  size_t bytes_ = 0;
};

}  // namespace mugen::capture::monitor
