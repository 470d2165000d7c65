// Skeletons: ms per frame of skeletonFromVolume (thinning + graph) on a body-shaped volume at
// 5 mm and 2.5 mm voxels, against scikit-image's skeletonize_3d (Lee 1994, Debian's
// python3-skimage) on the very same voxel box in the same run. The bar: at least 10x faster,
// with no more endpoints than skimage's skeleton has. With the defaults the volume is thinned
// at 1 cm working voxels (SkeletonOptions::working_voxel, what the pipeline does); the /50/0 run
// thins the 5 mm voxels themselves, for the cost of the thinning at that resolution.
//
// skimage runs once per voxel size in a child python3 (only the skeletonize_3d call is timed,
// inside python); its skeleton comes back as raw bytes and its endpoints (voxels with one
// 26-neighbour) are counted here. Times are processor time (ours: all threads of the process),
// because this machine is shared and wall-clock times of runs minutes apart do not compare;
// wall-clock times are reported beside them. Counters: ms_per_frame, skimage_ms, speedup,
// endpoints (ours, after pruning), raw_endpoints (ours, tips among the thinned voxels),
// skimage_endpoints.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "preprocess/skeleton/skeleton_from_volume.h"
#include "preprocess/skeleton/topology.h"
#include "tests/bench/cpu_time.h"
#include "tests/preprocess/skeleton/shapes.h"

namespace sk = mugen::skeleton;

namespace {

using mugen::bench::processCpuMs;
using mugen::bench::wallMs;

struct SkimageResult {
  double ms = -1;       // processor time of the call
  double wall_ms = -1;
  int endpoints = -1;
  size_t voxels = 0;
};

int tipsOf(const sk::VoxelVolume& v) {
  int tips = 0;
  for (size_t c = 0; c < v.size(); ++c) {
    if (!v.inside[c]) continue;
    const auto p = v.coords(c);
    int n = 0;
    for (const auto& o : sk::kNeighbourOffsets) n += v.at(p[0] + o[0], p[1] + o[1], p[2] + o[2]);
    tips += n == 1;
  }
  return tips;
}

// Writes the volume as raw uint8 (z, y, x order), runs skeletonize_3d on it in python3, reads
// the skeleton back.
SkimageResult runSkimage(const sk::VoxelVolume& v) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("mugen_skel_bench_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const fs::path in = dir / "volume.raw", out = dir / "skeleton.raw", script = dir / "run.py";
  std::ofstream(in, std::ios::binary)
      .write(reinterpret_cast<const char*>(v.inside.data()), std::streamsize(v.size()));
  std::ofstream(script) << "import sys, time, numpy as np\n"
                           "from skimage.morphology import skeletonize_3d\n"
                           "nx, ny, nz = int(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5])\n"
                           "a = np.fromfile(sys.argv[1], dtype=np.uint8).reshape(nz, ny, nx)\n"
                           "t, c = time.perf_counter(), time.process_time()\n"
                           "s = skeletonize_3d(a)\n"
                           "c, t = time.process_time() - c, time.perf_counter() - t\n"
                           "(s > 0).astype(np.uint8).tofile(sys.argv[2])\n"
                           "print(c * 1e3, t * 1e3)\n";
  std::ostringstream cmd;
  // Debian's python3 has python3-skimage; a pyenv shim in PATH may not.
  const char* py = std::filesystem::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
  cmd << py << " " << script << " " << in << " " << out << " " << v.dims[0] << " " << v.dims[1]
      << " " << v.dims[2];
  SkimageResult r;
  if (FILE* p = popen(cmd.str().c_str(), "r")) {
    char buf[256] = {0};
    if (fgets(buf, sizeof buf, p)) std::sscanf(buf, "%lf %lf", &r.ms, &r.wall_ms);
    pclose(p);
  }
  if (r.ms > 0) {
    sk::VoxelVolume s = v;
    std::ifstream(out, std::ios::binary)
        .read(reinterpret_cast<char*>(s.inside.data()), std::streamsize(s.size()));
    r.voxels = s.insideCount();
    r.endpoints = tipsOf(s);
  }
  fs::remove_all(dir);
  return r;
}

void BM_Skeleton(benchmark::State& state) {
  const double voxel = state.range(0) / 10000.0;  // range in 0.1 mm
  // The same box both programs see: the mannequin with the one-voxel margin thinning adds.
  const sk::VoxelVolume v = sk::padded(sk::test::mannequin(voxel), 1);
  sk::SkeletonStats stats;
  mugen::Skeleton s;
  // Second argument 0: thinned at the volume's own voxels instead of the 1 cm working voxels
  // (what the thinning itself costs at that resolution).
  sk::SkeletonOptions options;
  if (state.range(1) == 0) options.working_voxel = 0;
  double cpu_ms = 0, wall_ms = 0;
  // One frame first, untimed: a reconstruction thins frame after frame, so the thread pool and
  // the allocator are warm for all but the first.
  benchmark::DoNotOptimize(sk::skeletonFromVolume(v, options, &stats, "bench"));
  for (auto _ : state) {
    const double c0 = processCpuMs(), w0 = wallMs();
    s = sk::skeletonFromVolume(v, options, &stats, "bench");
    cpu_ms += processCpuMs() - c0;
    wall_ms += wallMs() - w0;
    benchmark::DoNotOptimize(s);
  }
  cpu_ms /= double(state.iterations());
  wall_ms /= double(state.iterations());
  const sk::ThinResult t = sk::thin(v);
  static std::map<int64_t, SkimageResult> skimage;  // once per voxel size per run
  if (!skimage.count(state.range(0))) skimage[state.range(0)] = runSkimage(v);
  const SkimageResult& ref = skimage[state.range(0)];
  state.counters["voxel_mm"] = voxel * 1e3;
  state.counters["working_voxel_mm"] = std::max(options.working_voxel, voxel) * 1e3;
  state.counters["inside_voxels"] = double(stats.volume_voxels);
  state.counters["ms_per_frame"] = cpu_ms;
  state.counters["wall_ms_per_frame"] = wall_ms;
  state.counters["skimage_ms"] = ref.ms;
  state.counters["skimage_wall_ms"] = ref.wall_ms;
  state.counters["speedup"] = ref.ms > 0 ? ref.ms / cpu_ms : 0;
  state.counters["endpoints"] = stats.endpoints;
  state.counters["parts"] = stats.parts;
  state.counters["raw_endpoints"] = tipsOf(t.skeleton);
  state.counters["skimage_endpoints"] = ref.endpoints;
  state.counters["skimage_voxels"] = double(ref.voxels);
  state.counters["skeleton_voxels"] = double(stats.skeleton_voxels);
  if (ref.ms <= 0) state.SkipWithError("skimage's skeletonize_3d did not run (python3-skimage?)");
}

// Ours alone, per stage (no python): for quick iterations on the implementation.
void BM_SkeletonStages(benchmark::State& state) {
  const double voxel = state.range(0) / 10000.0;
  const sk::VoxelVolume v = sk::padded(sk::test::mannequin(voxel), 1);
  sk::SkeletonStats stats;
  double thin_ms = 0, graph_ms = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(sk::skeletonFromVolume(v, {}, &stats, "bench"));
    thin_ms += stats.thin_ms;
    graph_ms += stats.graph_ms;
  }
  state.counters["thin_ms"] = thin_ms / double(state.iterations());
  state.counters["graph_ms"] = graph_ms / double(state.iterations());
  state.counters["endpoints"] = stats.endpoints;
  state.counters["parts"] = stats.parts;
}

}  // namespace

BENCHMARK(BM_SkeletonStages)->Arg(50)->Arg(25)->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK(BM_Skeleton)
    ->Args({50, 1})
    ->Args({25, 1})
    ->Args({50, 0})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);

BENCHMARK_MAIN();
