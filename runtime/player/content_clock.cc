#include "runtime/player/content_clock.h"

#include <cmath>

#include "core/error.h"

namespace mugen::runtime {

ContentClock::ContentClock(double content_fps, double display_hz) {
  MUGEN_CHECK(content_fps > 0 && std::isfinite(content_fps), "content clock",
              "content frame rate must be positive, got " << content_fps);
  MUGEN_CHECK(display_hz > 0 && std::isfinite(display_hz), "content clock",
              "display rate must be positive, got " << display_hz);
  content_mhz_ = static_cast<uint64_t>(std::llround(content_fps * 1000));
  display_mhz_ = static_cast<uint64_t>(std::llround(display_hz * 1000));
}

ContentClock::Tick ContentClock::tick() {
  // Display frame n shows content position n * content / display (in content frames).
  const unsigned __int128 scaled =
      static_cast<unsigned __int128>(display_frames_) * content_mhz_;
  const uint64_t index = static_cast<uint64_t>(scaled / display_mhz_);
  const uint64_t rem = static_cast<uint64_t>(scaled % display_mhz_);
  Tick t;
  t.content_index = index;
  t.advance = static_cast<uint32_t>(index - last_index_);
  t.alpha = static_cast<double>(rem) / static_cast<double>(display_mhz_);
  last_index_ = index;
  ++display_frames_;
  return t;
}

}  // namespace mugen::runtime
