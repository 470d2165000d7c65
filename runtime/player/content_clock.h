// Maps display frames to content frames without drift: 30 fps content on a 90 Hz display
// advances exactly one content frame every three display frames, for days. Rates are held as
// integer milli-hertz and positions computed from the display frame count, never accumulated.
#pragma once

#include <cstdint>

namespace mugen::runtime {

class ContentClock {
 public:
  ContentClock(double content_fps, double display_hz);

  struct Tick {
    uint64_t content_index;  // content frames since the start (floor of the position)
    uint32_t advance;        // content frames to step since the previous tick
    double alpha;            // blend toward the next content frame, in [0, 1)
  };
  Tick tick();  // one display frame
  uint64_t displayFrames() const { return display_frames_; }

 private:
  uint64_t content_mhz_, display_mhz_;
  uint64_t display_frames_ = 0;
  uint64_t last_index_ = 0;
};

}  // namespace mugen::runtime
