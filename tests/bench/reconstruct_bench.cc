// Reconstruction speed: the visual hull of a person-sized body seen by 8 cameras of 1024x768,
// carved coarse to fine and densely (every voxel on its own) on the same lattice, at 5 mm and
// 2.5 mm voxels, on one thread and on all cores; and a whole frame (segment, carve, mesh,
// colour). Arguments: voxel size in tenths of a millimetre, thread count (0: all cores).
#include <benchmark/benchmark.h>
#include <tbb/task_arena.h>

#include "preprocess/reconstruct/carve.h"
#include "preprocess/reconstruct/pipeline.h"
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
  }
};

const Studio& studio() {
  static const Studio s;
  return s;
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

void BM_ReconstructFrame(benchmark::State& state) {
  const Studio& s = studio();
  ReconstructConfig config;
  config.carve.voxel_size = state.range(0) * 1e-4;
  tbb::task_arena arena(threadsOf(state));
  FrameReport rep;
  for (auto _ : state) {
    arena.execute([&] {
      FrameOutput out = reconstructFrame(s.rig, s.frame, config, s.volume);
      rep = out.report;
      benchmark::DoNotOptimize(out.clip_frame.mesh.positions.data());
    });
  }
  state.counters["threads"] = threadsOf(state);
  state.counters["segment_ms"] = rep.timings.segment_s * 1e3;
  state.counters["carve_ms"] = rep.timings.carve_s * 1e3;
  state.counters["surface_ms"] = rep.timings.surface_s * 1e3;
  state.counters["colour_ms"] = rep.timings.colour_s * 1e3;
  state.counters["triangles"] = static_cast<double>(rep.triangles);
}

void carveArgs(benchmark::internal::Benchmark* b) {
  b->Args({50, 1})->Args({50, 0})->Args({25, 1})->Args({25, 0});
  b->Unit(benchmark::kMillisecond)->UseRealTime();
}

BENCHMARK(BM_CarveCoarseToFine)->Apply(carveArgs)->MinTime(1.0);
// A dense carve at 2.5 mm tests 512 million voxels: a handful of runs is plenty.
BENCHMARK(BM_CarveDense)->Apply(carveArgs)->Iterations(2);
BENCHMARK(BM_ReconstructFrame)
    ->Args({50, 0})
    ->Args({25, 0})
    ->Args({50, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3);

}  // namespace

BENCHMARK_MAIN();
