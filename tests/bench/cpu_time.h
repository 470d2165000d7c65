// Clocks for the benchmarks that report their own timings.
#pragma once

#include <chrono>
#include <ctime>

namespace mugen::bench {

// Processor time of the whole process (all threads), in ms: the comparison stays fair on a loaded
// machine, where wall-clock times of two programs run minutes apart are not comparable.
inline double processCpuMs() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

// A steady wall clock, in ms.
inline double wallMs() {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace mugen::bench
