// The one interface every camera backend (Aravis, V4L2, the virtual studio) implements, so that
// sync, recorder and daemon never know which hardware delivered a frame.
#pragma once

#include <cstdint>
#include <limits>
#include <optional>
#include <string>

#include "core/image.h"

namespace mugen::capture {

struct CameraFrame {
  Image image;
  uint64_t frame_id = 0;      // the device's running frame counter; gaps mean lost frames
  double host_time_s = 0;     // when the host received it (steady clock, seconds)
  double device_time_s = 0;   // the device's own timestamp, where it has one
};

struct CameraStats {
  uint64_t frames = 0;       // delivered to the caller
  uint64_t failures = 0;     // buffers the stream gave up on (missing packets, timeouts)
  uint64_t underruns = 0;    // frames lost because no stream buffer was free
  uint64_t missing_packets = 0;
  uint64_t resent_packets = 0;
  double temperature_c = std::numeric_limits<double>::quiet_NaN();  // NaN when not reported
};

class CameraSource {
 public:
  virtual ~CameraSource() = default;
  virtual const std::string& name() const = 0;
  virtual std::string serial() const = 0;   // serial, address or device path: how it was found
  virtual int width() const = 0;
  virtual int height() const = 0;
  virtual PixelFormat format() const = 0;

  virtual void start() = 0;  // begins streaming; throws mugen::Error naming the camera
  virtual void stop() = 0;
  // The next frame, or nullopt when none arrives within timeout_s (no error: sync decides).
  // Throws mugen::Error when the device is gone.
  virtual std::optional<CameraFrame> grab(double timeout_s) = 0;
  // Fires the camera's software trigger; only meaningful in software-trigger mode.
  virtual void softwareTrigger() {}
  virtual bool softwareTriggered() const { return false; }
  virtual CameraStats stats() = 0;
};

double steadySeconds();  // the clock host_time_s is on

// One reading of the realtime clock beside the steady clock, for moving a realtime timestamp
// (Aravis stamps buffers with g_get_real_time) onto the steady clock. Reading the two clocks one
// after the other is only as good as the gap between the reads: a thread preempted between them
// (tens of ms on a loaded machine) gets an offset wrong by that much, and a camera that keeps the
// smallest offset it has seen would then place every later frame that much too early, one frame
// set early from there on. So the realtime clock is read between two steady readings, until the
// bracket is at most `max_bracket_s` wide (the narrowest of `tries` otherwise), and the steady
// time is the bracket's midpoint.
struct ClockPair {
  double steady_s = 0, real_s = 0;
  double bracket_s = 0;  // the two steady readings' gap: the pair's uncertainty
  double toSteady(double real_s_value) const { return steady_s + (real_s_value - real_s); }
};
template <class Steady, class Real>
ClockPair readClockPair(Steady&& steady, Real&& real, double max_bracket_s = 50e-6, int tries = 16) {
  ClockPair best;
  best.bracket_s = std::numeric_limits<double>::infinity();
  for (int i = 0; i < tries; ++i) {
    const double a = steady();
    const double r = real();
    const double b = steady();
    if (b - a < best.bracket_s) best = ClockPair{0.5 * (a + b), r, b - a};
    if (best.bracket_s <= max_bracket_s) break;
  }
  return best;
}
ClockPair readClockPair();  // the steady clock and the realtime clock (CLOCK_REALTIME)

}  // namespace mugen::capture
