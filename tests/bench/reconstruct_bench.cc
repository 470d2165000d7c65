// Reconstruction speed. The visual hull of a person-sized body seen by 8 cameras of 1024x768,
// carved coarse to fine and densely (every voxel on its own) on the same lattice, at 5 mm and
// 2.5 mm voxels, on one thread and on all cores; and a whole frame (segment, carve, mesh,
// colour, skeleton) with each stage's time, on that synthetic body and on a take recorded in the
// virtual studio (the built-in actor walking, config/rig-studio8.json: 8 cameras 768x1024), at
// 1 cm and 5 mm. Arguments: voxel size in tenths of a millimetre, thread count (0: all cores).
//
//   reconstruct_bench [--take DIR] [benchmark flags]
//
// --take: the recorded frame set (default: $TMPDIR/mugen-reconstruct-bench-take, recorded there
// when it holds no take yet: 4 frame sets of `walk` at 30 fps).
#include <benchmark/benchmark.h>
#include <tbb/task_arena.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>

#include "capture/studio/sim_record.h"
#include "core/take.h"
#include "preprocess/reconstruct/carve.h"
#include "preprocess/reconstruct/colour.h"
#include "preprocess/reconstruct/pipeline.h"
#include "preprocess/reconstruct/surface.h"
#include "preprocess/skeleton/skeleton_from_volume.h"
#include "tests/preprocess/reconstruct/synthetic.h"

namespace {

using namespace mugen;
using namespace mugen::reconstruct;

struct Studio {
  std::vector<Camera> cams;
  std::vector<Mask> masks;
  Rig rig;
  FrameInput frame;
  Eigen::AlignedBox3d volume{Eigen::Vector3d(-1, -1, 0), Eigen::Vector3d(1, 1, 2)};

  Studio() {
    cams = test::ringCameras(8, 3.0, 2.2, Eigen::Vector3d(0, 0, 0.9), 1024, 768, 750);
    const auto person = test::syntheticPerson();
    rig.name = "bench";
    rig.cameras = cams;
    rig.capture_volume = volume;
    for (const Camera& c : cams) {
      masks.push_back(test::ballsSilhouette(c, person));
      Image plate, img;
      plate.width = img.width = c.width;
      plate.height = img.height = c.height;
      plate.data.resize(plate.expectedSize());
      for (size_t k = 0; k < plate.data.size(); k += 3)
        plate.data[k] = 140, plate.data[k + 1] = 130, plate.data[k + 2] = 110;
      img = plate;
      for (size_t k = 0; k < masks.back().data.size(); ++k)
        if (masks.back().data[k]) img.data[3 * k] = 40, img.data[3 * k + 1] = 90, img.data[3 * k + 2] = 200;
      frame.images.push_back(img);
      frame.plates.push_back(plate);
    }
    benchmark::DoNotOptimize(segmentFrame(rig, frame, ReconstructConfig{}));
  }
};

const Studio& studio() {
  static const Studio s;
  return s;
}

std::string g_take_dir;

// The recorded frame sets, read once: the take's cameras in its order, RGB8 images and plates.
struct Recorded {
  Rig rig;
  std::vector<FrameInput> frames;
  Eigen::AlignedBox3d volume;

  Recorded() {
    namespace fs = std::filesystem;
    if (!fs::exists(fs::path(g_take_dir) / "take.json")) {
      studio::SimRecordOptions o;
      o.actor = "builtin";
      o.motion = "walk";
      o.frames = 4;
      o.fps = 30;
      o.rig_path = std::string(MUGEN_SOURCE_DIR) + "/config/rig-studio8.json";
      o.out_dir = g_take_dir;
      o.masks = false;
      o.progress = false;
      studio::recordSimTake(o);
    }
    TakeReader take(g_take_dir);
    rig.name = take.rig().name;
    rig.capture_volume = take.rig().capture_volume;
    for (const TakeCamera& tc : take.info().cameras) rig.cameras.push_back(*take.rig().find(tc.name));
    volume = *rig.capture_volume;
    std::vector<Image> plates;
    for (size_t c = 0; c < rig.cameras.size(); ++c) plates.push_back(toRgb8(*take.background(c)));
    for (uint32_t f = 0; f < take.frameCount(); ++f) {
      FrameInput in;
      in.frame = f;
      in.timestamp = f / take.info().fps;
      for (const auto& img : take.readSet(f)) in.images.push_back(toRgb8(*img));
      in.plates = plates;
      in.masks.resize(rig.cameras.size());
      frames.push_back(std::move(in));
    }
    // A take's steady state: what is prepared once per take (the plates' blur) is ready.
    benchmark::DoNotOptimize(segmentFrame(rig, frames[0], ReconstructConfig{}));
  }
};

const Recorded& recorded() {
  static const Recorded r;
  return r;
}

int threadsOf(const benchmark::State& state) {
  return state.range(1) > 0 ? static_cast<int>(state.range(1))
                            : tbb::this_task_arena::max_concurrency();
}

template <typename Fn>
void runCarve(benchmark::State& state, Fn carve) {
  const Studio& s = studio();
  CarveParams p;
  p.voxel_size = state.range(0) * 1e-4;
  tbb::task_arena arena(threadsOf(state));
  CarveStats st;
  for (auto _ : state) {
    arena.execute([&] { benchmark::DoNotOptimize(carve(s.cams, s.masks, s.volume, p, &st)); });
  }
  state.counters["threads"] = threadsOf(state);
  state.counters["voxels_kept"] = static_cast<double>(st.voxels_kept);
  state.counters["tests"] = static_cast<double>(st.cells_tested + st.voxels_tested);
}

void BM_CarveCoarseToFine(benchmark::State& state) { runCarve(state, carveHull); }
void BM_CarveDense(benchmark::State& state) { runCarve(state, carveHullDense); }

// What `mugen-preprocess reconstruct` thins each frame with.
Skeleton thinFrame(const std::vector<uint8_t>& volume, const std::string& where) {
  return skeleton::skeletonFromVdbStream(volume, skeleton::SkeletonOptions{}, nullptr, where);
}

// Processor time of the whole process (every thread): a stage's cost in core time, which the
// other programs loading the machine do not inflate as they do wall time.
double cpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

enum Stage { kSegment, kCarve, kSurface, kColour, kSkeleton, kEncode, kStages };
const char* const kStageNames[kStages] = {"segment", "carve", "surface", "colour", "skeleton",
                                          "encode"};

// One frame through the stages reconstructFrame() runs, in its order, each timed on its own.
void frameStages(const Rig& rig, const FrameInput& in, const ReconstructConfig& config,
                 const Eigen::AlignedBox3d& volume, double wall[kStages], double cpu[kStages],
                 size_t* triangles) {
  using Clock = std::chrono::steady_clock;
  auto w0 = Clock::now();
  double c0 = cpuSeconds();
  auto lap = [&](Stage s) {
    const auto w1 = Clock::now();
    const double c1 = cpuSeconds();
    wall[s] += std::chrono::duration<double>(w1 - w0).count();
    cpu[s] += c1 - c0;
    w0 = w1, c0 = c1;
  };
  const std::vector<Mask> silhouettes = segmentFrame(rig, in, config);
  lap(kSegment);
  const auto hull = carveHull(rig.cameras, silhouettes, volume, config.carve);
  lap(kCarve);
  Mesh mesh = hullToMesh(*hull, config.surface);
  if (config.surface.refine_to_silhouettes)
    refineToSilhouettes(&mesh, rig.cameras, silhouettes, config.carve.voxel_size);
  lap(kSurface);
  colourMesh(&mesh, rig.cameras, in.images, config.colour, config.carve.voxel_size, nullptr,
             &silhouettes);
  lap(kColour);
  const std::vector<uint8_t> bytes = hullToBytes(*hull);
  lap(kEncode);
  benchmark::DoNotOptimize(thinFrame(bytes, "frame " + std::to_string(in.frame)));
  lap(kSkeleton);
  *triangles += mesh.triangles.size();
}

// Whole frames, cycling through `frames`; each stage's mean wall and processor time per frame
// as counters (cpu_* is core time: on N threads, the sum over them).
void runFrames(benchmark::State& state, const Rig& rig, const std::vector<const FrameInput*>& frames,
               const Eigen::AlignedBox3d& volume) {
  ReconstructConfig config;
  config.carve.voxel_size = state.range(0) * 1e-4;
  tbb::task_arena arena(threadsOf(state));
  double wall[kStages] = {}, cpu[kStages] = {};
  size_t n = 0, triangles = 0;
  for (auto _ : state) {
    arena.execute([&] {
      frameStages(rig, *frames[n % frames.size()], config, volume, wall, cpu, &triangles);
      ++n;
    });
  }
  const double k = 1e3 / static_cast<double>(std::max<size_t>(n, 1));
  double wall_sum = 0, cpu_sum = 0;
  for (int s = 0; s < kStages; ++s) {
    state.counters[std::string(kStageNames[s]) + "_ms"] = wall[s] * k;
    state.counters[std::string("cpu_") + kStageNames[s] + "_ms"] = cpu[s] * k;
    wall_sum += wall[s], cpu_sum += cpu[s];
  }
  state.counters["frame_ms"] = wall_sum * k;
  state.counters["cpu_frame_ms"] = cpu_sum * k;
  state.counters["threads"] = threadsOf(state);
  state.counters["triangles"] = static_cast<double>(triangles) / std::max<size_t>(n, 1);
}

void BM_ReconstructFrame(benchmark::State& state) {
  const Studio& s = studio();
  runFrames(state, s.rig, {&s.frame}, s.volume);
}

void BM_ReconstructRecordedFrame(benchmark::State& state) {
  const Recorded& r = recorded();
  std::vector<const FrameInput*> frames;
  for (const FrameInput& f : r.frames) frames.push_back(&f);
  runFrames(state, r.rig, frames, r.volume);
}

void carveArgs(benchmark::internal::Benchmark* b) {
  b->Args({50, 1})->Args({50, 0})->Args({25, 1})->Args({25, 0});
  b->Unit(benchmark::kMillisecond)->UseRealTime();
}

void frameArgs(benchmark::internal::Benchmark* b) {
  b->Args({100, 1})->Args({100, 0})->Args({50, 1})->Args({50, 0});
  b->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(4);
}

BENCHMARK(BM_CarveCoarseToFine)->Apply(carveArgs)->MinTime(1.0);
// A dense carve at 2.5 mm tests 512 million voxels: a handful of runs is plenty.
BENCHMARK(BM_CarveDense)->Apply(carveArgs)->Iterations(2);
BENCHMARK(BM_ReconstructFrame)->Apply(frameArgs);
BENCHMARK(BM_ReconstructRecordedFrame)->Apply(frameArgs);

}  // namespace

int main(int argc, char** argv) {
  const char* tmp = std::getenv("TMPDIR");
  g_take_dir = std::string(tmp && *tmp ? tmp : "/tmp") + "/mugen-reconstruct-bench-take";
  // --take DIR / --take=DIR is ours; everything else goes to Google Benchmark.
  int out = 1;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--take") == 0 && i + 1 < argc) {
      g_take_dir = argv[++i];
    } else if (std::strncmp(argv[i], "--take=", 7) == 0) {
      g_take_dir = argv[i] + 7;
    } else {
      argv[out++] = argv[i];
    }
  }
  argc = out;
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
