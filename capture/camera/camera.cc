#include "capture/camera/camera.h"

#include <chrono>
#include <ctime>

namespace mugen::capture {

double steadySeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

ClockPair readClockPair() {
  return readClockPair(steadySeconds, [] {
    timespec ts{};
    ::clock_gettime(CLOCK_REALTIME, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
  });
}

}  // namespace mugen::capture
