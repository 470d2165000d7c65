#include "preprocess/reconstruct/surface.h"

#include <gtest/gtest.h>

#include <cstdio>

#include "core/error.h"
#include "preprocess/reconstruct/carve.h"
#include "preprocess/reconstruct/colour.h"
#include "tests/preprocess/reconstruct/synthetic.h"
#include "tests/support/images.h"

namespace mugen::reconstruct {
namespace {

using test::Sphere;

HullGrid::Ptr ballGrid(double vs, const std::vector<Sphere>& balls) {
  auto g = HullGrid::create(false);
  g->setTransform(openvdb::math::Transform::createLinearTransform(vs));
  auto acc = g->getAccessor();
  for (const Sphere& b : balls) {
    const int r = static_cast<int>(std::ceil(b.radius / vs)) + 1;
    const openvdb::Coord c(static_cast<int>(std::lround(b.centre.x() / vs)),
                           static_cast<int>(std::lround(b.centre.y() / vs)),
                           static_cast<int>(std::lround(b.centre.z() / vs)));
    for (int z = -r; z <= r; ++z)
      for (int y = -r; y <= r; ++y)
        for (int x = -r; x <= r; ++x) {
          const openvdb::Coord ijk = c + openvdb::Coord(x, y, z);
          const Eigen::Vector3d p(ijk.x() * vs, ijk.y() * vs, ijk.z() * vs);
          if ((p - b.centre).norm() <= b.radius) acc.setValueOn(ijk, true);
        }
  }
  return g;
}

// The masks' hull carved in kCarveVoxel voxels within `box`, as a mesh with the default surface
// settings.
constexpr double kCarveVoxel = 0.01;
Mesh carvedMesh(const std::vector<Camera>& cams, const std::vector<Mask>& masks, const Eigen::AlignedBox3d& box) {
  CarveParams cp;
  cp.voxel_size = kCarveVoxel;
  return hullToMesh(*carveHull(cams, masks, box, cp), SurfaceParams{});
}

TEST(Surface, ClosedOutwardMeshOfTheHull) {
  const double vs = 0.01;
  auto grid = ballGrid(vs, {{{0, 0, 0}, 0.3}});
  SurfaceParams p;
  p.smoothing_iterations = 0;
  SurfaceStats st;
  const Mesh m = hullToMesh(*grid, p, &st);
  ASSERT_FALSE(m.empty());
  EXPECT_TRUE(m.isClosed());
  EXPECT_TRUE(st.closed);
  EXPECT_EQ(m.connectedComponents(), 1);
  m.validate("sphere");
  EXPECT_EQ(m.triangleCount(), 2 * st.quads);
  // Outward winding: positive volume close to the ball's, normals pointing away from the centre.
  const double v = 4.0 / 3.0 * M_PI * 0.027;
  EXPECT_NEAR(m.signedVolume(), v, 0.03 * v);
  size_t outward = 0;
  for (size_t i = 0; i < m.vertexCount(); ++i)
    outward += m.normals[i].dot(m.positions[i].normalized()) > 0.5f;
  EXPECT_GT(outward, m.vertexCount() * 99 / 100);
  // The surface lies within a voxel of the ball's.
  double worst = 0;
  for (const auto& q : m.positions) worst = std::max(worst, std::abs(q.cast<double>().norm() - 0.3));
  EXPECT_LT(worst, vs);
}

TEST(Surface, RefinementMovesTheVoxelSurfaceOntoTheSilhouetteCones) {
  // A 30 cm ball seen by 64 cameras on a ring at its height: near its equator the visual hull is
  // the ball itself to within 0.4 mm (the hull there is a 64-gon around the circle), so the
  // distance to the ball is the surface's error. 1 cm voxels put the voxel surface up to half a
  // voxel off; the refined one lies within a fraction of a pixel (1.8 mm at 2.5 m, f = 1400).
  const double vs = 0.01, r = 0.3;
  const std::vector<Sphere> ball = {{{0, 0, 0}, r}};
  const auto cams = test::ringCameras(64, 2.5, 0.0, Eigen::Vector3d::Zero(), 400, 400, 1400);  // the ball spans 336 px
  std::vector<Mask> masks;
  for (const auto& c : cams) masks.push_back(test::sphereSilhouette(c, ball));
  SurfaceParams p;
  p.smoothing_iterations = 0;
  const Mesh voxel = hullToMesh(*ballGrid(vs, ball), p);
  Mesh refined = voxel;
  const size_t moved = refineToSilhouettes(&refined, cams, masks, vs);
  EXPECT_GT(moved, voxel.vertexCount() * 9 / 10);
  EXPECT_EQ(refined.triangles, voxel.triangles);
  EXPECT_TRUE(refined.isClosed());
  EXPECT_EQ(refined.connectedComponents(), 1);
  auto equatorError = [&](const Mesh& m) {
    double sum = 0;
    int n = 0;
    for (const auto& q : m.positions)
      if (std::abs(q.z()) < 0.05) sum += std::abs(q.cast<double>().norm() - r), ++n;
    return sum / n;
  };
  const double e0 = equatorError(voxel), e1 = equatorError(refined);
  std::printf("ball equator: voxel surface %.2f mm off, refined %.2f mm\n", e0 * 1e3, e1 * 1e3);
  EXPECT_LT(e1, 0.6 * e0);
  EXPECT_LT(e1, 0.001);
  // Every moved vertex sits on the boundary: just inside it is in every silhouette, just outside
  // some camera carves it.
  size_t on_boundary = 0;
  for (size_t i = 0; i < refined.vertexCount(); ++i) {
    const Eigen::Vector3d q = refined.positions[i].cast<double>(), n = refined.normals[i].cast<double>();
    bool in = true, out = false;
    for (size_t c = 0; c < cams.size(); ++c) {
      Eigen::Vector2d a, b;
      cams[c].project(q - 0.002 * n, &a);
      cams[c].project(q + 0.002 * n, &b);
      in = in && masks[c].at(static_cast<int>(std::lround(a.x())), static_cast<int>(std::lround(a.y())));
      out = out || !masks[c].at(static_cast<int>(std::lround(b.x())), static_cast<int>(std::lround(b.y())));
    }
    on_boundary += in && out;
  }
  EXPECT_GT(on_boundary, refined.vertexCount() * 9 / 10);
}

TEST(Surface, SmallSpuriousComponentsAreRemoved) {
  const double vs = 0.01;
  auto grid = ballGrid(vs, {{{0, 0, 0}, 0.3}, {{0.6, 0, 0}, 0.025}});
  SurfaceParams p;
  p.smoothing_iterations = 0;
  SurfaceStats st;
  const Mesh m = hullToMesh(*grid, p, &st);
  EXPECT_EQ(st.components_found, 2);
  EXPECT_EQ(st.components_removed, 1);
  EXPECT_EQ(m.connectedComponents(), 1);
  EXPECT_TRUE(m.isClosed());
  EXPECT_LT(m.bounds().max().x(), 0.32f);
  m.validate("after removal");
  // Two comparable bodies both stay.
  auto two = ballGrid(vs, {{{0, 0, 0}, 0.3}, {{0.7, 0, 0}, 0.2}});
  EXPECT_EQ(hullToMesh(*two, p).connectedComponents(), 2);
}

TEST(Surface, TaubinSmoothingDoesNotShrink) {
  const double vs = 0.01;
  auto grid = ballGrid(vs, {{{0, 0, 0}, 0.3}});
  SurfaceParams p;
  p.smoothing_iterations = 0;
  const Mesh raw = hullToMesh(*grid, p);
  p.smoothing_iterations = 20;
  const Mesh smooth = hullToMesh(*grid, p);
  EXPECT_TRUE(smooth.isClosed());
  EXPECT_NEAR(smooth.signedVolume(), raw.signedVolume(), 0.01 * raw.signedVolume());
  // Smoother: the vertices' distances from the centre spread less.
  auto spread = [](const Mesh& m) {
    double s = 0, s2 = 0;
    for (const auto& q : m.positions) {
      const double r = q.cast<double>().norm();
      s += r, s2 += r * r;
    }
    const double n = static_cast<double>(m.vertexCount());
    return std::sqrt(std::max(0.0, s2 / n - (s / n) * (s / n)));
  };
  EXPECT_LT(spread(smooth), spread(raw) * 0.8);
  // Long runs: plain Laplacian smoothing (mu = 0, which the config refuses) shrinks the ball,
  // Taubin keeps its size.
  Mesh laplace = raw, taubin = raw;
  taubinSmooth(&laplace, 200, 0.5, 0.0);
  taubinSmooth(&taubin, 200, 0.5, -0.53);
  EXPECT_LT(laplace.signedVolume(), raw.signedVolume() * 0.9);
  EXPECT_NEAR(taubin.signedVolume(), raw.signedVolume(), 0.02 * raw.signedVolume());
}

TEST(Surface, EmptyHullGivesEmptyMesh) {
  auto g = HullGrid::create(false);
  EXPECT_TRUE(hullToMesh(*g, SurfaceParams{}).empty());
}

// Colour: two balls painted red and blue in every camera's image; the blue one hides behind
// the red one in some views, so visibility decides whose colour its vertices get.
TEST(Colour, MostFrontalUnoccludedCameraGivesTheColour) {
  const std::vector<Sphere> red = {{{0.25, 0, 0}, 0.2}}, blue = {{{-0.25, 0, 0}, 0.2}};
  std::vector<Camera> cams = test::ringCameras(6, 3.0, 0.5, Eigen::Vector3d::Zero(), 240, 180, 220);
  std::vector<Image> images;
  std::vector<Mask> masks;
  for (const Camera& c : cams) {
    const Mask r = test::sphereSilhouette(c, red), b = test::sphereSilhouette(c, blue);
    // Depth order per pixel: whichever ball's hit is nearer.
    Image img;
    img.width = c.width;
    img.height = c.height;
    img.data.assign(img.expectedSize(), 20);
    Mask both(c.width, c.height);
    for (int y = 0; y < c.height; ++y)
      for (int x = 0; x < c.width; ++x) {
        const size_t k = static_cast<size_t>(y) * c.width + x;
        if (!r.data[k] && !b.data[k]) continue;
        both.data[k] = 255;
        const Eigen::Vector3d d = c.unprojectRay(Eigen::Vector2d(x, y));
        auto hit = [&](const Sphere& s) {
          const Eigen::Vector3d oc = s.centre - c.center();
          const double t = oc.dot(d), h2 = s.radius * s.radius - (oc - t * d).squaredNorm();
          return h2 < 0 ? 1e9 : t - std::sqrt(h2);
        };
        const bool is_red = hit(red[0]) < hit(blue[0]);
        uint8_t* p = &img.data[k * 3];
        p[0] = is_red ? 220 : 30, p[1] = 30, p[2] = is_red ? 30 : 220;
      }
    images.push_back(img);
    masks.push_back(both);
  }
  Mesh mesh =
      carvedMesh(cams, masks, Eigen::AlignedBox3d(Eigen::Vector3d(-0.6, -0.4, -0.4), Eigen::Vector3d(0.6, 0.4, 0.4)));
  ColourParams colp;
  ColourStats st;
  colourMesh(&mesh, cams, images, colp, kCarveVoxel, &st);
  ASSERT_EQ(mesh.colors.size(), mesh.vertexCount());
  EXPECT_EQ(st.seen + st.filled, st.vertices);
  EXPECT_GT(st.seen, st.vertices * 3 / 4);  // the hull's bridge between the balls is hidden
  size_t right = 0, total = 0;
  for (size_t i = 0; i < mesh.vertexCount(); ++i) {
    const Eigen::Vector3d p = mesh.positions[i].cast<double>();
    const double dr = (p - red[0].centre).norm() - 0.2, db = (p - blue[0].centre).norm() - 0.2;
    if (std::min(dr, db) > 0.005) continue;  // hull bulges between the balls: no truth there
    ++total;
    const int r = mesh.colors[i][0], b = mesh.colors[i][2];
    right += dr < db ? r > b + 60 : b > r + 60;
  }
  EXPECT_GT(total, 1000u);
  EXPECT_GT(right, total * 97 / 100) << right << " of " << total;
}

TEST(Colour, DepthMapSeesTheNearestSurface) {
  const double vs = 0.01;
  auto grid = ballGrid(vs, {{{0, 0, 0}, 0.3}});
  const Mesh m = hullToMesh(*grid, SurfaceParams{});
  const Camera cam = test::lookAtCamera("c", Eigen::Vector3d(0, -3, 0), Eigen::Vector3d::Zero(),
                                        200, 200, 300);
  const DepthMap d = renderDepth(m, cam, 1.0);
  EXPECT_NEAR(d.at(100, 100), 2.7, 0.01);  // the near side of the ball
  EXPECT_FALSE(std::isfinite(d.at(5, 5)));
  EXPECT_TRUE(visibleIn(d, cam, Eigen::Vector3d(0, -0.3, 0), 0.02));
  EXPECT_FALSE(visibleIn(d, cam, Eigen::Vector3d(0, 0.3, 0), 0.02));  // the far side
}

// Colour at the outline: every camera's outline pixels mix the red ball half and half with the
// green background (as antialiased or defocused edges do). Four cameras round the ball: a vertex
// midway between two is seen 45 degrees off by both, 1-3 px from their outlines. It must not take
// the green in: with the silhouettes the sample moves rim_px inside. (Measured: 3292 greenish of
// 12780 vertices without, 384 at rim_px 2, because the bilinear sample at 2 px still reaches the
// band, and none at 2.5.)
TEST(Colour, SamplesAtTheOutlineAreTakenFromInside) {
  const std::vector<Sphere> ball = {{{0, 0, 0}, 0.25}};
  std::vector<Camera> cams = test::ringCameras(4, 3.0, 0.5, Eigen::Vector3d::Zero(), 240, 180, 220);
  std::vector<Image> images;
  std::vector<Mask> masks;
  for (const Camera& c : cams) {
    const Mask m = test::sphereSilhouette(c, ball);
    Image img = test::blankImage(c.width, c.height);
    for (int y = 0; y < c.height; ++y)
      for (int x = 0; x < c.width; ++x) {
        const bool in = m.at(x, y);
        bool rim = false;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int xx = std::clamp(x + dx, 0, c.width - 1), yy = std::clamp(y + dy, 0, c.height - 1);
            rim = rim || m.at(xx, yy) != in;
          }
        uint8_t* p = &img.data[(static_cast<size_t>(y) * c.width + x) * 3];
        const Rgb red{200, 40, 40}, green{20, 200, 20}, mixed{110, 120, 30};
        const Rgb& col = rim ? mixed : in ? red : green;
        p[0] = col[0], p[1] = col[1], p[2] = col[2];
      }
    images.push_back(img);
    masks.push_back(m);
  }
  Mesh plain =
      carvedMesh(cams, masks, Eigen::AlignedBox3d(Eigen::Vector3d(-0.4, -0.4, -0.4), Eigen::Vector3d(0.4, 0.4, 0.4)));
  Mesh pulled = plain;
  const auto greenish = [](const Mesh& m) {
    size_t n = 0;
    for (const Rgb& c : m.colors) n += c[1] > 60;
    return n;
  };
  ColourParams colp;
  colourMesh(&plain, cams, images, colp, kCarveVoxel);
  colourMesh(&pulled, cams, images, colp, kCarveVoxel, nullptr, &masks);
  // Without the silhouettes the outline shows, in bands midway between the cameras.
  std::printf("greenish vertices: %zu plain, %zu pulled, of %zu\n", greenish(plain), greenish(pulled), plain.vertexCount());
  EXPECT_GT(greenish(plain), plain.vertexCount() / 10);
  EXPECT_LT(greenish(pulled), pulled.vertexCount() / 500) << greenish(pulled) << " of " << pulled.vertexCount();
  // A silhouette of the wrong size is an error naming the camera.
  std::vector<Mask> wrong = masks;
  wrong[2] = Mask(10, 10);
  Mesh again = plain;
  EXPECT_THROW(colourMesh(&again, cams, images, colp, kCarveVoxel, nullptr, &wrong), Error);
}

}  // namespace
}  // namespace mugen::reconstruct
