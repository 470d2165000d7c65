// The skeleton survey: scores every clip of a studio folder laid out as tools/demo.sh leaves it
// (takes/<name>/ with the studio's ground truth, clips/<name>.clip reconstructed with volumes)
// against the ground-truth joints, rethinning each frame's stored volume with the current code.
// One benchmark per clip; its counters are the figures docs/skeletons.md quotes (human topology,
// six parts, points within 4 cm, limb bones covered along 80 %, ms per frame), and one line per
// clip is printed as well. A clip without its take is scored for its part counts only.
//
//   MUGEN_SKELETON_STUDIO_DIR=DIR build/tests/bench/skeleton_survey_bench
//
// MUGEN_SKELETON_VERBOSE=1 prints each frame that misses a bar. The options can be overridden
// from the environment for tuning (surveyOptions below). MUGEN_SKELETON_TRUTH_SOLID=VOXEL thins
// the ground-truth mesh's own solid at VOXEL metres instead of the hull, and prints how close
// the ground truth brings an arm to the torso and one leg to the other: what the skeleton could
// do with a perfect volume.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "tests/preprocess/skeleton/studio_score.h"

namespace {

namespace fs = std::filesystem;
namespace sk = mugen::skeleton;
namespace ss = mugen::skeleton::studio_score;

// The defaults, each overridable from the environment.
sk::SkeletonOptions surveyOptions() {
  sk::SkeletonOptions o;
  auto env = [](const char* name, double& value) {
    if (const char* v = std::getenv(name)) value = std::atof(v);
  };
  env("MUGEN_SKELETON_OPEN", o.open_radius);
  env("MUGEN_SKELETON_RESTORE", o.restore_limb_fraction);
  env("MUGEN_SKELETON_WORKING_VOXEL", o.working_voxel);
  env("MUGEN_SKELETON_SPUR", o.graph.spur_ratio);
  env("MUGEN_SKELETON_MERGE", o.graph.merge_ratio);
  env("MUGEN_SKELETON_SHORT_LIMB", o.graph.short_limb_ratio);
  env("MUGEN_SKELETON_LOOP", o.graph.loop_ratio);
  env("MUGEN_SKELETON_TIP", o.thin.min_tip_radius_voxels);
  env("MUGEN_SKELETON_CONT_OFFSET", o.graph.continue_offset_ratio);
  env("MUGEN_SKELETON_CONT_EXIT", o.graph.continue_exit_ratio);
  env("MUGEN_SKELETON_CONT_DEPTH", o.graph.continue_depth_ratio);
  env("MUGEN_SKELETON_CONT_CAP", o.graph.continue_cap_ratio);
  env("MUGEN_SKELETON_CONT_JOIN", o.graph.continue_min_join_ratio);
  if (std::getenv("MUGEN_SKELETON_NO_CONT")) o.graph.continue_limbs = false;
  if (std::getenv("MUGEN_SKELETON_NO_RETRY")) o.graph.continue_retry_proximal = false;
  env("MUGEN_SKELETON_CORNER_TURN", o.graph.corner_min_turn_deg);
  if (std::getenv("MUGEN_SKELETON_NO_SHARPEN")) o.graph.sharpen_corners = false;
  if (std::getenv("MUGEN_SKELETON_FEET_FORK")) o.graph.one_end_per_foot = false;
  if (const char* v = std::getenv("MUGEN_SKELETON_MAX_ENDS")) o.graph.max_ends = std::atoi(v);
  return o;
}

struct Totals {
  int frames = 0, human = 0;
  std::map<int, int> parts;
} totals;

void surveyClip(benchmark::State& state, const std::string& name, const std::string& clip,
                const std::string& take) {
  const bool verbose = std::getenv("MUGEN_SKELETON_VERBOSE") != nullptr;
  ss::ClipScore c;
  for (auto _ : state) c = ss::scoreClip(name, clip, take, surveyOptions(), verbose);
  ss::print(c);
  totals.frames += c.frames;
  totals.human += c.human;
  for (const auto& [k, n] : c.parts) totals.parts[k] += n;
  const double frames = std::max(1, c.frames);
  state.counters["frames"] = c.frames;
  state.counters["human_pct"] = 100.0 * c.human / frames;
  state.counters["modal_parts"] = c.modal_parts;
  state.counters["modal_pct"] = 100.0 * c.modal_frames / frames;
  state.counters["near_4cm_pct"] = 100.0 * double(c.points_near) / double(std::max<size_t>(1, c.points));
  state.counters["frames_all_near"] = c.frames_all_near;
  state.counters["frames_covered"] = c.frames_covered;
  state.counters["max_cm"] = 100 * c.max_distance;
  state.counters["ms_per_frame"] = c.thin_ms / frames;
  state.counters["fused"] = c.fused;
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  const char* root = std::getenv("MUGEN_SKELETON_STUDIO_DIR");
  if (!root) {
    std::fprintf(stderr, "skeleton_survey_bench: set MUGEN_SKELETON_STUDIO_DIR to a folder with "
                         "takes/ and clips/ (as tools/demo.sh leaves it)\n");
    return 2;
  }
  std::vector<fs::path> clips;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(fs::path(root) / "clips", ec))
    if (e.path().extension() == ".clip") clips.push_back(e.path());
  if (ec || clips.empty()) {
    std::fprintf(stderr, "skeleton_survey_bench: %s/clips: no .clip files\n", root);
    return 2;
  }
  std::sort(clips.begin(), clips.end());
  for (const auto& p : clips) {
    const std::string name = p.stem().string();
    const std::string take = (fs::path(root) / "takes" / name).string();
    benchmark::RegisterBenchmark(("survey/" + name).c_str(), surveyClip, name, p.string(), take)
        ->Iterations(1)
        ->Unit(benchmark::kMillisecond);
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  std::string all;
  for (const auto& [k, n] : totals.parts) all += " " + std::to_string(k) + ":" + std::to_string(n);
  std::printf("all: %d frames, human %.1f %%, parts {%s }\n", totals.frames,
              100.0 * totals.human / std::max(1, totals.frames), all.c_str());
  return 0;
}
