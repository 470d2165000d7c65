// The monitor's pieces without a daemon: silhouettes by background subtraction, the coarse
// carve of a sphere seen by a ring of cameras, and the hull panel.
#include "capture/monitor/hull.h"

#include <gtest/gtest.h>

#include "capture/monitor/camera_view.h"
#include "capture/monitor/render.h"
#include "tests/capture/monitor/sphere_scene.h"

using namespace mugen;
using namespace mugen::capture::monitor;

namespace {

std::vector<CameraView> segmentScene(const test::SphereScene& s, int scale) {
  std::vector<CameraView> views(s.rig.cameras.size());
  for (size_t i = 0; i < views.size(); ++i) {
    views[i].scale = scale;
    updateView(s.with_sphere[i], {}, &views[i]);
    setPlate(s.empty[i], &views[i]);
    segmentView({}, &views[i]);
  }
  return views;
}

}  // namespace

TEST(MonitorView, SilhouetteIsTheSphereAndExposureIsMeasured) {
  const auto s = test::makeSphereScene(4, 640, 480);
  const auto views = segmentScene(s, 4);
  for (size_t c = 0; c < views.size(); ++c) {
    const CameraView& v = views[c];
    ASSERT_EQ(v.width, 160);
    ASSERT_EQ(v.height, 120);
    // Every reduced pixel wholly inside or wholly outside the sphere is classified right.
    size_t checked = 0, wrong = 0;
    for (int y = 0; y < v.height; ++y)
      for (int x = 0; x < v.width; ++x) {
        int in = 0;
        for (int yy = 4 * y; yy < 4 * y + 4; ++yy)
          for (int xx = 4 * x; xx < 4 * x + 4; ++xx) in += s.inside[c][static_cast<size_t>(yy) * 640 + xx];
        if (in != 0 && in != 16) continue;
        ++checked;
        wrong += (v.mask[static_cast<size_t>(y) * v.width + x] != 0) != (in == 16);
      }
    EXPECT_GT(checked, 15000u);
    EXPECT_LE(wrong, checked / 200) << v.name;
    EXPECT_GT(v.silhouette_share, 0.01);
    EXPECT_TRUE(v.warnings.empty()) << v.warnings.front();
    EXPECT_GT(v.sharpness, 2.0);
  }
  // A white frame is clipped; a black one dark and without detail.
  CameraView v;
  v.scale = 4;
  Image white = s.empty[0], black = s.empty[0];
  std::fill(white.data.begin(), white.data.end(), 255);
  std::fill(black.data.begin(), black.data.end(), 3);
  updateView(white, {}, &v);
  ASSERT_FALSE(v.warnings.empty());
  EXPECT_NE(v.warnings[0].find("clipped"), std::string::npos);
  updateView(black, {}, &v);
  ASSERT_EQ(v.warnings.size(), 2u);
  EXPECT_NE(v.warnings[0].find("dark"), std::string::npos);
  EXPECT_NE(v.warnings[1].find("soft focus"), std::string::npos);
}

TEST(MonitorHull, SphereIsCarvedAroundItsVolumeAndDrawn) {
  const auto s = test::makeSphereScene(8, 640, 480);
  const auto views = segmentScene(s, 4);
  CoarseHull hull(s.rig, *s.rig.capture_volume, 0.02, std::vector<int>(8, 4));
  std::vector<const uint8_t*> masks, colours;
  for (const auto& v : views) {
    masks.push_back(v.mask.data());
    colours.push_back(v.rgb.data());
  }
  const HullResult r = hull.carve(masks, colours);
  // A visual hull holds the sphere and, from eight views, not much more.
  const double sphere_voxels = 4.0 / 3 * M_PI * std::pow(s.radius, 3) / std::pow(0.02, 3);
  EXPECT_GT(r.occupied, 0.9 * sphere_voxels);
  EXPECT_LT(r.occupied, 1.6 * sphere_voxels);
  ASSERT_FALSE(r.bounds.isEmpty());
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(r.bounds.min()[a], s.centre[a] - s.radius, 0.08) << "axis " << a;
    EXPECT_NEAR(r.bounds.max()[a], s.centre[a] + s.radius, 0.08) << "axis " << a;
  }
  ASSERT_GT(r.surface.size(), 1000u);
  // Coloured from the sphere (200-215), not the wall (40, 100); the hull's outermost voxels
  // project onto silhouette edges, whose reduced pixels mix the two.
  size_t bright = 0;
  for (const Surfel& p : r.surface) {
    bright += p.rgb[0] >= 180;
    EXPECT_NEAR(p.normal.norm(), 1.0f, 1e-4f);
  }
  EXPECT_GT(bright, r.surface.size() * 8 / 10);
  // Nothing without silhouettes.
  EXPECT_EQ(hull.carve(std::vector<const uint8_t*>(8, nullptr), colours).occupied, 0u);
  // The panel shows the hull: grey pixels beyond the dark background and the blue edges.
  const Image panel = renderHull(r, hull.volume(), 0.02, 0.3, 320, 320);
  size_t grey = 0;
  for (size_t i = 0; i < panel.data.size(); i += 3)
    grey += panel.data[i] > 90 && std::abs(panel.data[i] - panel.data[i + 2]) < 20;
  EXPECT_GT(grey, 1000u);  // the sphere covers about 1800 pixels of this panel
  const Image view = composeMonitor(views, panel, "test");
  EXPECT_EQ(view.width, 4 * 260 + 4 + 320 + 4);
  EXPECT_GE(view.height, 320);
}

// The tiles' reduction is the floor of each block's mean, channel by channel, for every scale
// the monitor picks (random pixels, so no pattern hides an off-by-one).
TEST(MonitorView, ReductionIsTheBlockMeanOfEveryChannel) {
  uint32_t seed = 12345;
  auto next = [&] { return static_cast<uint8_t>((seed = seed * 1664525u + 1013904223u) >> 24); };
  for (const PixelFormat f : {PixelFormat::kMono8, PixelFormat::kRgb8})
    for (const int s : {1, 2, 4, 6, 16}) {
      Image img;
      img.width = 103, img.height = 77, img.format = f;
      img.data.resize(img.expectedSize());
      for (auto& b : img.data) b = next();
      if (s == 16) std::fill(img.data.begin(), img.data.end(), 255);  // the largest sums
      int w = 0, h = 0;
      std::vector<uint8_t> rgb;
      reduceToRgb(img, s, &w, &h, &rgb);
      ASSERT_EQ(w, img.width / s);
      ASSERT_EQ(h, img.height / s);
      const int ch = f == PixelFormat::kRgb8 ? 3 : 1;
      for (int v = 0; v < h; ++v)
        for (int u = 0; u < w; ++u)
          for (int c = 0; c < 3; ++c) {
            uint32_t sum = 0;
            for (int y = v * s; y < v * s + s; ++y)
              for (int x = u * s; x < u * s + s; ++x) sum += img.data[(static_cast<size_t>(y) * img.width + x) * ch + (ch == 3 ? c : 0)];
            ASSERT_EQ(rgb[(static_cast<size_t>(v) * w + u) * 3 + c], sum / (s * s))
                << "format " << static_cast<int>(f) << ", scale " << s << ", pixel " << u << "," << v << ", channel " << c;
          }
    }
}
