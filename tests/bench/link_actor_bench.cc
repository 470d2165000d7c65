// The voxelised-actor proxy that chose the link threshold (docs/linking.md, section 5): the
// built-in actor's five motions (50 frames each at 30 fps), its own closed mesh voxelised at 1 cm
// and thinned by the project's skeleton code, then linked with the default options. Counters:
// the mean % of transitionable frames over the 20 ordered pairs of different clips, whether the
// graph is strongly connected, frames in its largest component, and frames whose skeleton failed.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <string>
#include <unistd.h>

#include "capture/studio/builtin_actor.h"
#include "core/clip.h"
#include "preprocess/link/link_command.h"
#include "preprocess/skeleton/skeleton_from_volume.h"
#include "tests/support/voxelise.h"

namespace {

using namespace mugen;

constexpr int kFrames = 50;
constexpr double kFps = 30;
constexpr double kVoxel = 0.01;
const char* const kMotions[] = {"idle", "walk", "wave", "jump", "crouch"};

void BM_LinkVoxelisedActor(benchmark::State& state) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("mugen-link-actor-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const auto actor = studio::makeBuiltinActor(studio::ActorPlacement{});
  link::LinkOptions opt;
  size_t invalid = 0;
  for (const char* motion : kMotions) {
    const std::string path = (dir / (std::string(motion) + ".clip")).string();
    ClipWriter w(path, motion, kFps);
    for (int f = 0; f < kFrames; ++f) {
      ClipFrame fr;
      fr.skeleton = skeleton::skeletonFromVolume(test::voxelise(actor->pose(motion, f / kFps).mesh, kVoxel));
      invalid += fr.skeleton.valid ? 0 : 1;
      fr.timestamp = f / kFps;
      fr.source_frame = f;
      w.append(fr);
    }
    w.finish();
    opt.clips.push_back(path);
  }
  opt.out = (dir / "graph").string();
  nlohmann::json report;
  for (auto _ : state) report = link::runLink(opt);
  state.counters["mean_percent"] = report["transitionable"]["mean_percent"].get<double>();
  state.counters["strongly_connected"] = report["graph"]["strongly_connected"].get<bool>() ? 1 : 0;
  state.counters["clips"] = report["graph"]["clips"].get<double>();
  state.counters["frames_in_largest_scc"] = report["graph"]["frames_in_largest_scc"].get<double>();
  state.counters["invalid_frames"] = static_cast<double>(invalid);
  fs::remove_all(dir);
}
BENCHMARK(BM_LinkVoxelisedActor)->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
