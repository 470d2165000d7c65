// `mugen-capture monitor`: a live view for staff beside a running daemon. It attaches to the
// daemon's monitor feed (capture/monitor/feed.h), shows every camera's newest frame as a tile
// with its silhouette and warnings (exposure, focus, drops), and a coarse coloured hull of the
// performer turning inside the capture volume. In a GLFW window, or headless writing a PNG every
// N hull updates. docs/capture.md, "The monitor".
#pragma once

#include <string>

#include "capture/monitor/camera_view.h"

namespace CLI {
class App;
}

namespace mugen::capture::monitor {

struct MonitorOptions {
  std::string socket;
  std::string rig;          // overrides the daemon's rig
  double voxel_m = 0.02;
  double rate_hz = 15;      // hull updates asked for (the daemon feeds frames at about this rate)
  bool headless = false;
  std::string out_dir;      // headless: PNGs go here
  int png_every = 30;       // headless: one PNG per this many hull updates (0: only the last)
  double seconds = 0;       // stop after this long (0: until interrupted or the window closes)
  int tile_width = 256;
  int hull_size = 480;      // the hull panel's side in pixels
  double turn_deg_s = 30;   // how fast the hull view turns
  ViewThresholds thresholds;
  std::string report;
};

int runMonitor(const MonitorOptions& options);
void addMonitorCommand(CLI::App& app);

}  // namespace mugen::capture::monitor
