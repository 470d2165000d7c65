// The monitor's window: shows the composed view (an RGB8 image) scaled to the window, and turns
// the hull view while the left mouse button drags. GLFW; needs a display.
#pragma once

#include <memory>

#include "core/image.h"

namespace mugen::capture::monitor {

class MonitorWindow {
 public:
  MonitorWindow(int width, int height);  // throws mugen::Error without a display
  ~MonitorWindow();
  MonitorWindow(const MonitorWindow&) = delete;
  MonitorWindow& operator=(const MonitorWindow&) = delete;
  void show(const Image& rgb);
  bool closed() const;
  double dragRadians() const { return drag_rad_; }  // added to the hull view's turn

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  double drag_rad_ = 0;
};

}  // namespace mugen::capture::monitor
