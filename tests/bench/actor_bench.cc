// How long posing an actor takes (the virtual studio poses once per frame, before rendering all
// cameras): the built-in humanoid (~24k vertices) and the shared glTF assets.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <string>

#include "capture/studio/actor.h"

namespace {

using mugen::studio::ActorPlacement;
using mugen::studio::loadActor;

void posing(benchmark::State& state, const std::string& spec, const std::string& motion) {
  if (spec != "builtin" && !std::filesystem::exists(spec)) {
    state.SkipWithError(("shared test data absent: " + spec).c_str());
    return;
  }
  ActorPlacement place;
  place.height_m = 1.8;
  const auto actor = loadActor(spec, place);
  double t = 0;
  size_t vertices = 0;
  for (auto _ : state) {
    const auto posed = actor->pose(motion, t);
    vertices = posed.mesh.vertexCount();
    benchmark::DoNotOptimize(posed.mesh.positions.data());
    t += 1.0 / 30;
  }
  state.counters["vertices"] = static_cast<double>(vertices);
  state.counters["poses_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()),
                                                     benchmark::Counter::kIsRate);
}

const std::string kData = MUGEN_SHARED_DATA;

BENCHMARK_CAPTURE(posing, builtin_walk, std::string("builtin"), std::string("walk"))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(posing, soldier_walk, kData + "/gltf/Soldier.glb", std::string("Walk"))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(posing, robot_wave, kData + "/gltf/RobotExpressive.glb", std::string("Wave"))
    ->Unit(benchmark::kMillisecond);

// Loading includes decoding textures (Soldier) or meshing the level set (built-in, first time).
void loading(benchmark::State& state, const std::string& spec) {
  if (!std::filesystem::exists(spec)) {
    state.SkipWithError(("shared test data absent: " + spec).c_str());
    return;
  }
  for (auto _ : state) benchmark::DoNotOptimize(loadActor(spec, ActorPlacement{}));
}
BENCHMARK_CAPTURE(loading, soldier, kData + "/gltf/Soldier.glb")->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
