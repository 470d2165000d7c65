// The virtual studio: time to render one frame set (8 cameras, 768x1024, the rig-studio8 rig)
// of a posed actor, with 4x MSAA and without, and with the actor posed in the same loop. The
// goal: well under 1 s of wall time per frame set on the 2-core build machine, so that the
// demo's 5 motions x 50 frame sets render in minutes.
//
// The actor is Soldier.glb scaled to 1.8 m (Walk) when the shared data is there, else the
// built-in actor (walk). Counters: cpu_ms_per_set is processor time of the whole process (all of
// llvmpipe's threads), the fair measure on a shared machine; wall_ms_per_set beside it.
#include <benchmark/benchmark.h>

#include <chrono>
#include <ctime>
#include <filesystem>

#include "capture/studio/actor.h"
#include "capture/studio/renderer.h"
#include "capture/studio/rig_builder.h"
#include "core/rig.h"
#include "tests/bench/cpu_time.h"

namespace studio = mugen::studio;

namespace {

using mugen::bench::processCpuMs;

struct Scene {
  std::unique_ptr<studio::Actor> actor;
  std::string motion;
};

Scene& scene() {
  static Scene s = [] {
    Scene sc;
    const std::string soldier = std::string(MUGEN_SHARED_DATA) + "/gltf/Soldier.glb";
    studio::ActorPlacement place;
    if (std::filesystem::exists(soldier)) {
      place.height_m = 1.8;
      sc.actor = studio::loadActor(soldier, place);
      sc.motion = "Walk";
    } else {
      sc.actor = studio::loadActor("builtin", place);
      sc.motion = "walk";
    }
    return sc;
  }();
  return s;
}

void BM_RenderFrameSet(benchmark::State& state) {
  const int samples = static_cast<int>(state.range(0));
  const bool pose_each = state.range(1) != 0;
  const mugen::Rig rig = studio::makeRingRig({});  // = config/rig-studio8.json (tested)
  studio::StudioRenderer renderer(rig, {.samples = samples, .noise_sigma = 2});
  Scene& s = scene();
  studio::PosedActor posed = s.actor->pose(s.motion, 0);
  renderer.render(posed, 0);  // shader variants compile on first use
  uint32_t frame = 1;
  double cpu = 0, wall = 0;
  for (auto _ : state) {
    const double c0 = processCpuMs();
    const auto w0 = std::chrono::steady_clock::now();
    if (pose_each) posed = s.actor->pose(s.motion, frame / 30.0);
    auto views = renderer.render(posed, frame++);
    benchmark::DoNotOptimize(views.data());
    cpu += processCpuMs() - c0;
    wall += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - w0).count();
  }
  state.counters["cpu_ms_per_set"] = cpu / state.iterations();
  state.counters["wall_ms_per_set"] = wall / state.iterations();
  state.counters["cameras"] = static_cast<double>(rig.cameras.size());
}
BENCHMARK(BM_RenderFrameSet)
    ->ArgNames({"samples", "pose"})
    ->Args({4, 0})
    ->Args({1, 0})
    ->Args({4, 1})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(10);

}  // namespace

BENCHMARK_MAIN();
