// Frame time per stereo pair at 2 x 1440x1600 (side by side), the target being 90 Hz. The mesh
// is a reconstructed clip's frame when MUGEN_BENCH_CLIP names one (e.g. out/demo/clips/walk.clip
// after `make demo`), else a body-sized closed mesh of similar density (~60k triangles).
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdlib>

#include "core/clip.h"
#include "core/gl/context.h"
#include "core/gl/gl.h"
#include "runtime/render/renderer.h"
#include "runtime/runtime_config.h"

namespace {

using namespace mugen;

Mesh bodySizedMesh() {
  // A capsule 1.75 m tall, 25 cm in radius, tessellated like a 1 cm visual hull.
  Mesh m;
  const int rings = 175, seg = 160;
  for (int i = 0; i <= rings; ++i) {
    const float z = 1.75f * i / rings;
    const float r = 0.25f * std::sqrt(std::max(0.0f, 1.0f - std::pow(2 * z / 1.75f - 1, 8.0f)));
    for (int k = 0; k < seg; ++k) {
      const float a = 2 * static_cast<float>(M_PI) * k / seg;
      m.positions.push_back({r * std::cos(a), r * std::sin(a), z});
      m.colors.push_back({static_cast<uint8_t>(120 + 100 * (i % 2)), 90, 70});
    }
  }
  for (int i = 0; i < rings; ++i)
    for (int k = 0; k < seg; ++k) {
      const uint32_t a = i * seg + k, b = i * seg + (k + 1) % seg;
      m.triangles.push_back({a, b, a + seg});
      m.triangles.push_back({b, b + seg, a + seg});
    }
  m.computeNormals();
  return m;
}

void StereoPair(benchmark::State& state) {
  gl::EglOffscreenContext ctx;
  ctx.makeCurrent();
  Mesh mesh;
  if (const char* clip = std::getenv("MUGEN_BENCH_CLIP")) {
    mesh = ClipReader(clip).read(0).mesh;
  } else {
    mesh = bodySizedMesh();
  }
  runtime::RenderSettings rs;
  const runtime::RuntimeConfig cfg = runtime::RuntimeConfig::defaults();
  rs.eye_width = 1440;
  rs.eye_height = 1600;
  rs.mode = runtime::StereoMode::kSideBySide;
  rs.screen = cfg.screen;
  runtime::Renderer renderer(rs);
  runtime::AvatarDraw a{&mesh, Eigen::Isometry3d::Identity()};
  const bool dissolve = state.range(0) != 0;
  for (auto _ : state) {
    renderer.render(a, dissolve ? &a : nullptr, dissolve ? 0.5 : 0.0, cfg.head, cfg.eye_separation);
    glFinish();
  }
  state.counters["triangles"] = static_cast<double>(mesh.triangleCount());
  state.counters["pairs_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()),
                                                      benchmark::Counter::kIsRate);
  state.SetLabel(dissolve ? "cross-dissolving two content frames" : "one content frame");
}
BENCHMARK(StereoPair)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);

}  // namespace

BENCHMARK_MAIN();
