// Touch latency: 100 touches, alternating right and left hand of the synthetic avatar, each
// switching motion by rule. Measures the wall time from the poll that delivered the touching
// report to the end of the first Playback::step() after the request (the first frame displayed
// on the path to the new motion), and the display frames until the target motion shows.
// Rendering is on (EGL, small mono eyes) when a context is available.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <filesystem>
#include <memory>

#include "core/error.h"
#include "core/gl/context.h"
#include "runtime/input/replay.h"
#include "runtime/input/scripted_path.h"
#include "runtime/touch/interaction.h"
#include "tests/runtime/touch/synthetic_avatar.h"

namespace {

using namespace mugen;
using namespace mugen::runtime;

void BM_TouchLatency(benchmark::State& state) {
  const std::string dir = (std::filesystem::temp_directory_path() / "mugen_touch_bench").string();
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  test::touch::writeAvatarGraph(dir);
  std::unique_ptr<gl::EglOffscreenContext> ctx;
  try {
    ctx = std::make_unique<gl::EglOffscreenContext>();
    ctx->makeCurrent();
  } catch (const Error&) {
  }
  const int touches = 100;
  std::vector<double> latency, frames;
  for (auto _ : state) {
    PlaybackOptions po;
    po.graph_dir = dir;
    po.render = ctx != nullptr;
    po.mode = "interactive";
    po.stereo = StereoMode::kMono;
    po.config.eye_width = 320;
    po.config.eye_height = 360;
    po.config.display_hz = 90;
    po.config.start_clip = "idle";
    input::InteractionConfig ic;
    ic.touch.rules = {{"right_arm", "wave"}, {"left_arm", "idle"}};
    // Each touch: 1.5 s away from the hand, 1.5 s on it (3 cm off), the hands alternating.
    std::vector<input::PathKey> keys;
    for (int k = 0; k < touches; ++k) {
      const double s = k % 2 == 0 ? -1 : 1, t0 = 3.0 * k;
      const double hx = s * -test::touch::kRightHandX;  // +-0.75
      keys.push_back({t0, {hx + s * 0.4, -0.6, 1.35}});
      keys.push_back({t0 + 1.4, {hx + s * 0.4, -0.6, 1.35}});
      keys.push_back({t0 + 1.5, {hx + s * 0.03, 0, 1.35}});
      keys.push_back({t0 + 2.9, {hx + s * 0.03, 0, 1.35}});
    }
    touch::Interaction inter(ic, std::make_unique<input::ReplaySource>(input::hydraPath(keys, ic.input)));
    Playback p(po);
    const uint64_t n = static_cast<uint64_t>((3.0 * touches + 2) * po.config.display_hz);
    for (uint64_t i = 0; i < n; ++i) {
      inter.update(p, static_cast<double>(i) / po.config.display_hz);
      inter.afterStep(p.step());
    }
    for (const auto& r : inter.touches()) {
      if (r.latency_ms >= 0) latency.push_back(r.latency_ms);
      if (r.frames_to_motion >= 0) frames.push_back(static_cast<double>(r.frames_to_motion));
    }
  }
  auto median = [](std::vector<double> v) {
    if (v.empty()) return -1.0;
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  auto mx = [](const std::vector<double>& v) { return v.empty() ? -1.0 : *std::max_element(v.begin(), v.end()); };
  state.counters["touches"] = static_cast<double>(latency.size());
  state.counters["first_frame_ms_median"] = median(latency);
  state.counters["first_frame_ms_max"] = mx(latency);
  state.counters["frames_to_motion_median"] = median(frames);
  state.counters["frames_to_motion_max"] = mx(frames);
  state.counters["rendered"] = ctx ? 1 : 0;
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_TouchLatency)->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
