#include "capture/camera/camera.h"

#include <chrono>

namespace mugen::capture {

double steadySeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace mugen::capture
