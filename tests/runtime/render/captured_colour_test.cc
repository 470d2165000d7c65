// The avatar is shown in the colours the cameras captured: a headless mono render of a clip
// frame with the default runtime config against the frame's own vertex colours, interpolated
// over the same triangles by a ray cast through each pixel centre.
#include <gtest/gtest.h>

#include <cmath>
#include <glm/glm.hpp>
#include <limits>
#include <optional>
#include <random>

#include "core/clip.h"
#include "core/error.h"
#include "core/gl/context.h"
#include "runtime/render/renderer.h"
#include "runtime/runtime_config.h"
#include "tests/support/egl_test.h"
#include "tests/support/test_support.h"

namespace mugen::runtime {
namespace {

// A body-sized capsule of stacked rings (1.7 m tall) with a different colour at every vertex,
// written to a clip and read back, so the colours are what a clip frame carries.
Mesh colouredBody() {
  Mesh m;
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> level(20, 235);
  const int rings = 24, segments = 32;
  for (int r = 0; r <= rings; ++r) {
    const double v = static_cast<double>(r) / rings;
    const double z = 0.05 + 1.6 * v;
    const double radius = 0.05 + 0.2 * std::sin(M_PI * v);
    for (int s = 0; s < segments; ++s) {
      const double a = 2 * M_PI * s / segments;
      m.positions.push_back({static_cast<float>(radius * std::cos(a)), static_cast<float>(radius * std::sin(a)),
                             static_cast<float>(z)});
      m.colors.push_back(Rgb{static_cast<uint8_t>(level(rng)), static_cast<uint8_t>(level(rng)),
                             static_cast<uint8_t>(level(rng))});
    }
  }
  for (int r = 0; r < rings; ++r)
    for (int s = 0; s < segments; ++s) {
      const uint32_t a = r * segments + s, b = r * segments + (s + 1) % segments;
      const uint32_t c = a + segments, d = b + segments;
      m.triangles.push_back({a, b, d});
      m.triangles.push_back({a, d, c});
    }
  m.computeNormals();
  return m;
}

struct Hit {
  size_t triangle;
  double u, v;  // barycentric weights of the triangle's second and third vertex
};

// Nearest triangle a ray meets (Moller-Trumbore), if any.
std::optional<Hit> castRay(const Mesh& m, const glm::dvec3& o, const glm::dvec3& dir) {
  std::optional<Hit> best;
  double best_t = std::numeric_limits<double>::max();
  for (size_t i = 0; i < m.triangles.size(); ++i) {
    const auto& tri = m.triangles[i];
    auto p = [&](int k) {
      const auto& q = m.positions[tri[k]];
      return glm::dvec3(q.x(), q.y(), q.z());
    };
    const glm::dvec3 e1 = p(1) - p(0), e2 = p(2) - p(0);
    const glm::dvec3 h = glm::cross(dir, e2);
    const double det = glm::dot(e1, h);
    if (std::abs(det) < 1e-12) continue;
    const glm::dvec3 s = o - p(0);
    const double u = glm::dot(s, h) / det;
    if (u < 0 || u > 1) continue;
    const glm::dvec3 q = glm::cross(s, e1);
    const double v = glm::dot(dir, q) / det;
    if (v < 0 || u + v > 1) continue;
    const double t = glm::dot(e2, q) / det;
    if (t > 1e-6 && t < best_t) {
      best_t = t;
      best = Hit{i, u, v};
    }
  }
  return best;
}

struct ColourDifference {
  double mean_levels = 0;
  size_t pixels = 0;
};

ColourDifference renderAgainstVertexColours(const Mesh& mesh, const RuntimeConfig& cfg) {
  RenderSettings rs;
  rs.eye_width = 240;
  rs.eye_height = 270;
  rs.mode = StereoMode::kMono;
  rs.screen = cfg.screen;
  rs.near_m = cfg.near_m;
  rs.far_m = cfg.far_m;
  rs.relight = cfg.relight;
  Renderer renderer(rs);
  renderer.render(AvatarDraw{&mesh, Eigen::Isometry3d::Identity()}, nullptr, 0, cfg.head, cfg.eye_separation);
  const Image img = renderer.readOutput();
  const EyeView view = offAxisView(cfg.screen, eyePosition(cfg.head, cfg.screen, cfg.eye_separation, 0),
                                   cfg.near_m, cfg.far_m);
  const glm::dmat4 world_from_clip = glm::inverse(view.projection * view.view);
  auto ray = [&](double px, double py) {
    const double x = (px + 0.5) / img.width * 2 - 1, y = 1 - (py + 0.5) / img.height * 2;
    const glm::dvec4 a = world_from_clip * glm::dvec4(x, y, -1, 1), b = world_from_clip * glm::dvec4(x, y, 1, 1);
    const glm::dvec3 o = glm::dvec3(a) / a.w;
    return std::make_pair(o, glm::normalize(glm::dvec3(b) / b.w - o));
  };
  ColourDifference d;
  double sum = 0;
  for (int py = 1; py + 1 < img.height; py += 2)
    for (int px = 1; px + 1 < img.width; px += 2) {
      const auto [o, dir] = ray(px, py);
      const std::optional<Hit> hit = castRay(mesh, o, dir);
      if (!hit) continue;
      // Only pixels whose neighbours show the avatar too: the silhouette blends with the floor.
      bool inside = true;
      for (const auto& [dx, dy] : {std::pair{-1, 0}, {1, 0}, {0, -1}, {0, 1}}) {
        const auto [o2, dir2] = ray(px + dx, py + dy);
        inside = inside && castRay(mesh, o2, dir2).has_value();
      }
      if (!inside) continue;
      const auto& tri = mesh.triangles[hit->triangle];
      const uint8_t* got = &img.data[(static_cast<size_t>(py) * img.width + px) * 3];
      for (int ch = 0; ch < 3; ++ch) {
        const double want = (1 - hit->u - hit->v) * mesh.colors[tri[0]][ch] + hit->u * mesh.colors[tri[1]][ch] +
                            hit->v * mesh.colors[tri[2]][ch];
        sum += std::abs(got[ch] - want);
      }
      ++d.pixels;
    }
  d.mean_levels = d.pixels ? sum / (3.0 * d.pixels) : 0;
  return d;
}

struct CapturedColour : test::EglTest {
  void SetUp() override {
    EglTest::SetUp();
    if (IsSkipped()) return;
    test::TempDir dir;
    {
      ClipWriter w(dir.str("body.clip"), "body", 30);
      ClipFrame f;
      f.mesh = colouredBody();
      w.append(f);
      w.finish();
    }
    mesh = ClipReader(dir.str("body.clip")).read(0).mesh;
  }
  Mesh mesh;
};

TEST_F(CapturedColour, DefaultRenderShowsTheVertexColoursWithinThreeLevels) {
  const ColourDifference d = renderAgainstVertexColours(mesh, RuntimeConfig::defaults());
  std::printf("captured colour: %zu avatar pixels, mean difference %.2f levels\n", d.pixels, d.mean_levels);
  ASSERT_GT(d.pixels, 500u);
  EXPECT_LE(d.mean_levels, 3.0);
}

TEST_F(CapturedColour, RelitRenderShadesTheColoursAgain) {
  RuntimeConfig cfg = RuntimeConfig::defaults();
  cfg.relight = true;
  const ColourDifference d = renderAgainstVertexColours(mesh, cfg);
  ASSERT_GT(d.pixels, 500u);
  EXPECT_GT(d.mean_levels, 10.0);
}

}  // namespace
}  // namespace mugen::runtime
