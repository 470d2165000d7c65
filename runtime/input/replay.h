// Recorded report streams (docs/input.md, "Recording format"): JSON lines, a header
//   {"format": "mugen-input", "version": 1, "device": "hydra"}
// then one line per report {"t": seconds since the start, "hex": "<report bytes>"}.
// Reports are kept bit for bit, so a replay goes through the same parser as the live device.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/fileio.h"
#include "runtime/input/report_source.h"

namespace mugen::runtime::input {

struct Recording {
  DeviceKind device = DeviceKind::kHydra;
  std::vector<TimedReport> reports;  // non-decreasing t
};

Recording readRecording(const std::string& path);  // throws mugen::Error (file, line, why)
void writeRecording(const std::string& path, const Recording& r);  // atomic

// Appends reports as they come (record-input): the file appears under its name at commit().
class RecordingWriter {
 public:
  RecordingWriter(const std::string& path, DeviceKind device);
  void append(const TimedReport& r);
  void commit();
  size_t count() const { return count_; }

 private:
  AtomicFile file_;
  size_t count_ = 0;
};

// Plays a recording back as if it were the device: report i arrives at t_i + start, where
// start is the caller's clock at the first poll (or the given offset).
class ReplaySource : public ReportSource {
 public:
  explicit ReplaySource(Recording rec, double start_s = 0);
  DeviceKind device() const override { return rec_.device; }
  void poll(double now_s, std::vector<TimedReport>& out) override;
  std::string status() const override { return next_ < rec_.reports.size() ? "replaying" : "finished"; }

 private:
  Recording rec_;
  double start_s_;
  size_t next_ = 0;
};

}  // namespace mugen::runtime::input
