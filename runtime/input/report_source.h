// Where HID reports come from: a live device (hid_source.h) or a recording (replay.h). The
// runtime polls once per display frame and takes every report that has arrived.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "runtime/input/device.h"

namespace mugen::runtime::input {

struct TimedReport {
  double t_s = 0;  // arrival, seconds on the source's clock (recordings: since the start)
  std::vector<uint8_t> bytes;
};

class ReportSource {
 public:
  virtual ~ReportSource() = default;
  virtual DeviceKind device() const = 0;
  // Appends the reports that arrived up to `now_s` (the caller's clock). Never throws for
  // device trouble: a vanished device is reported through status() and retried.
  virtual void poll(double now_s, std::vector<TimedReport>& out) = 0;
  virtual std::string status() const = 0;  // "connected", "searching", "lost", "finished", ...
};

}  // namespace mugen::runtime::input
