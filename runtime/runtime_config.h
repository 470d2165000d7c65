// The runtime config (JSON, see config/runtime.json and docs/runtime.md): the display, the
// physical screen and the viewer's head for off-axis stereo, the player, scripted requests.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "runtime/render/stereo.h"

namespace mugen::runtime {

struct ScriptedRequest {
  double at_s = 0;   // content time
  std::string clip;  // motion to switch to
};

struct RuntimeConfig {
  // Display: per-eye size for offscreen renders; the window's size for windowed ones.
  int eye_width = 960, eye_height = 1080;
  double display_hz = 90;
  int monitor = 0;          // GLFW monitor index for full screen
  bool fullscreen = false;

  Screen screen;            // where the picture is, in the world
  HeadPose head;            // where the viewer is (fixed, or the tracker's last pose)
  double eye_separation = 0.064;
  double near_m = 0.05, far_m = 50;

  std::string mode = "random";
  std::string start_clip;
  std::map<std::string, double> weights;
  uint64_t seed = 1;
  double min_segment_s = 1.5;  // random mode: shortest stay in a clip
  bool relight = false;        // render.lighting "relit": shade the captured colours again

  size_t cache_frames = 96;  // decoded frames kept in memory
  std::vector<ScriptedRequest> script;
  std::string source;  // the file it was loaded from (for errors naming its fields); empty: defaults

  // Default values with the screen fitted to a life-size performer 3 m in front of the viewer.
  static RuntimeConfig defaults();
  static RuntimeConfig load(const std::string& path);  // throws mugen::Error (file, field, why)
};

}  // namespace mugen::runtime
