// The studio renderer against geometry whose projection is known: a test actor (an ellipsoid
// body standing on the floor) seen through a ring rig with lens distortion. The rendered mask
// must agree with the mesh projected through Camera::project and rasterised independently.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "capture/studio/lens.h"
#include "capture/studio/lighting.h"
#include "capture/studio/renderer.h"
#include "capture/studio/rig_builder.h"
#include "core/error.h"
#include "tests/capture/studio/silhouette.h"
#include "tests/support/test_support.h"

namespace mugen::studio {
namespace {

// A closed UV ellipsoid with per-vertex colours: centre (0, 0, 0.9), radii 0.25, 0.18, 0.9.
PosedActor testActor(double dx = 0) {
  PosedActor a;
  const int nu = 48, nv = 32;
  const Eigen::Vector3d c(dx, 0, 0.9), r(0.25, 0.18, 0.9);
  a.mesh.positions.push_back((c + Eigen::Vector3d(0, 0, -r.z())).cast<float>());
  for (int j = 1; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      const double th = M_PI * j / nv, ph = 2 * M_PI * i / nu;
      const Eigen::Vector3d d(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph),
                              -std::cos(th));
      a.mesh.positions.push_back((c + r.cwiseProduct(d)).cast<float>());
    }
  a.mesh.positions.push_back((c + Eigen::Vector3d(0, 0, r.z())).cast<float>());
  const uint32_t top = static_cast<uint32_t>(a.mesh.positions.size() - 1);
  auto ring = [&](int j, int i) { return static_cast<uint32_t>(1 + (j - 1) * nu + (i % nu)); };
  for (int i = 0; i < nu; ++i) a.mesh.triangles.push_back({0, ring(1, i + 1), ring(1, i)});
  for (int j = 1; j < nv - 1; ++j)
    for (int i = 0; i < nu; ++i) {
      a.mesh.triangles.push_back({ring(j, i), ring(j, i + 1), ring(j + 1, i + 1)});
      a.mesh.triangles.push_back({ring(j, i), ring(j + 1, i + 1), ring(j + 1, i)});
    }
  for (int i = 0; i < nu; ++i) a.mesh.triangles.push_back({ring(nv - 1, i), ring(nv - 1, i + 1), top});
  for (const auto& p : a.mesh.positions)
    a.mesh.colors.push_back(p.z() > 1.2 ? Rgb{200, 150, 120} : Rgb{60, 70, 140});
  for (const auto& p : a.mesh.positions)  // the ellipsoid's gradient
    a.mesh.normals.push_back(
        (p.cast<double>() - c).cwiseQuotient(r.cwiseProduct(r)).normalized().cast<float>());
  a.joints = {{"root", -1}};
  a.joint_positions = {c};
  return a;
}

TEST(StudioLens, ShaderProjectionMatchesCameraProject) {
  const Rig rig = makeRingRig({});
  for (const Camera& cam : rig.cameras) {
    const LensLimits lim = lensLimits(cam);
    EXPECT_GT(lim.r_max, lim.r_corner);
    for (double x = -0.6; x <= 0.6; x += 0.3)
      for (double z = 0; z <= 2.0; z += 0.5) {
        const Eigen::Vector3d p(x, 0.2, z);
        const Eigen::Vector2d a = cam.project(p);
        const Eigen::Vector2d b = shaderProject(cam, lim, cam.cam_from_world * p);
        EXPECT_NEAR((a - b).norm(), 0, 1e-9) << cam.name;
      }
  }
}

TEST(StudioLens, AFoldingLensIsRejected) {
  RingRigSpec spec;
  spec.distortion.k1 = -0.9;  // folds back well inside a 60 degree image
  const Rig rig = makeRingRig(spec);
  try {
    lensLimits(rig.cameras[0]);
    FAIL() << "accepted a folding lens";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cam00"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("folds"), std::string::npos) << e.what();
  }
}

TEST(StudioRenderer, MaskMatchesProjectedMeshThroughDistortion) {
  RingRigSpec spec;
  spec.cameras = 4;
  spec.width = 512;
  spec.height = 384;
  spec.distortion.k1 = -0.12;  // stronger than the studio rigs, to make errors visible
  const Rig rig = makeRingRig(spec);
  StudioRenderer renderer(rig, {.samples = 4, .texture_size = 256});
  const PosedActor actor = testActor(0.1);
  const auto views = renderer.render(actor, 0, true);
  ASSERT_EQ(views.size(), rig.cameras.size());
  for (size_t c = 0; c < rig.cameras.size(); ++c) {
    const Camera& cam = rig.cameras[c];
    const cv::Mat rendered(cam.height, cam.width, CV_8UC1,
                           const_cast<uint8_t*>(views[c].mask.data.data()));
    const cv::Mat truth = test::projectMeshMask(actor.mesh, cam);
    const double iou = test::maskIoU(rendered, truth);
    EXPECT_GE(iou, 0.99) << cam.name;
    std::printf("%s IoU %.5f\n", cam.name.c_str(), iou);
    const cv::Mat color(cam.height, cam.width, CV_8UC3,
                        const_cast<uint8_t*>(views[c].color.data.data()));
    cv::Mat bgr;
    cv::cvtColor(color, bgr, cv::COLOR_RGB2BGR);
    if (std::getenv("MUGEN_STUDIO_DUMP"))
      cv::imwrite(std::string(std::getenv("MUGEN_STUDIO_DUMP")) + "/" + cam.name + ".png", bgr);
  }
}


// A ball of radius r at centre c appended to `a` (a UV sphere, outward normals).
void addBall(PosedActor* a, const Eigen::Vector3d& c, double r, Rgb colour) {
  const int nu = 32, nv = 16;
  Mesh& m = a->mesh;
  const uint32_t base = static_cast<uint32_t>(m.positions.size());
  for (int j = 0; j <= nv; ++j)
    for (int i = 0; i <= nu; ++i) {
      const double th = M_PI * j / nv, ph = 2 * M_PI * i / nu;
      const Eigen::Vector3d d(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph),
                              -std::cos(th));
      m.positions.push_back((c + r * d).cast<float>());
      m.normals.push_back(d.cast<float>());
      m.colors.push_back(colour);
    }
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      const uint32_t v00 = base + j * (nu + 1) + i, v01 = v00 + 1, v10 = v00 + nu + 1,
                     v11 = v10 + 1;
      m.triangles.push_back({v00, v01, v11});
      m.triangles.push_back({v00, v11, v10});
    }
}

// The light of lighting.h evaluated in C++ against what the renderer draws where a camera sees
// the surface frontally: lit, in the shadow a ball casts on the body, and in its penumbra. The
// pixel nearest a vertex is emulated as the shaders compute it (light per vertex, interpolated
// perspective-correctly with the albedo and the shadow lookup point; the key light's visibility
// per fragment), and the ground truth's colour of the vertex itself is compared too.
TEST(StudioRenderer, LitColoursInCppMatchTheRenderedPixels) {
  RingRigSpec spec;
  spec.cameras = 4;
  spec.width = 384;
  spec.height = 512;
  const Rig rig = makeRingRig(spec);
  StudioRenderer renderer(rig, {.samples = 4, .texture_size = 256});
  const StudioLight& light = renderer.light();
  PosedActor actor = testActor();
  // The ball hangs towards the key light from a point on the body's lit side: its shadow falls
  // on the body where cameras see it.
  const Eigen::Vector3d on_body(-0.2, -0.1, 1.0);
  const Eigen::Vector3d ball = on_body - 0.3 * light.key_dir;
  const double ball_r = 0.07;
  const size_t body_vertices = actor.mesh.positions.size();
  addBall(&actor, ball, ball_r, {220, 220, 220});
  const auto views = renderer.render(actor, 0);
  const std::vector<Rgb> lit = renderer.litActorColours(actor);
  ASSERT_EQ(lit.size(), actor.mesh.positions.size());

  const Mesh& mesh = actor.mesh;
  const KeyShadowMap map(mesh, fitShadow(light, mesh, RenderOptions{}.shadow_softness_m),
                         RenderOptions{}.shadow_map_size);
  std::vector<std::vector<size_t>> ring(body_vertices);
  for (size_t t = 0; t < mesh.triangles.size(); ++t)
    for (uint32_t v : mesh.triangles[t])
      if (v < body_vertices) ring[v].push_back(t);
  auto p3 = [&](uint32_t v) { return mesh.positions[v].cast<double>(); };
  auto n3 = [&](uint32_t v) { return mesh.normals[v].cast<double>().normalized(); };

  double worst[3] = {0, 0, 0}, err_sum[3] = {0, 0, 0}, vertex_sum = 0;
  int count[3] = {0, 0, 0};  // lit, shadowed, penumbra
  for (size_t c = 0; c < rig.cameras.size(); ++c) {
    const Camera& cam = rig.cameras[c];
    const Eigen::Vector3d centre = cam.center();
    for (size_t v = 0; v < body_vertices; ++v) {
      const Eigen::Vector3d p = p3(v);
      const Eigen::Vector3d d = (centre - p).normalized();
      if (n3(v).dot(d) < 0.8) continue;          // frontal views only
      if (std::abs(p.z() - 1.2) < 0.12) continue;  // not at the albedo's edge
      // Clear of the ball's outline in this camera.
      const double along = std::max(0.0, (ball - p).dot(d));
      if ((p + along * d - ball).norm() < ball_r + 0.03) continue;
      const Eigen::Vector2d px = cam.project(p);
      const Eigen::Vector2d pix(std::round(px.x()), std::round(px.y()));
      if (!cam.inImage(pix, 1)) continue;
      // The triangle around the vertex that covers the pixel centre, and its perspective-correct
      // barycentrics there (clip w is the camera depth).
      Eigen::Vector3d bary;
      const Triangle* tri = nullptr;
      for (size_t t : ring[v]) {
        const Triangle& tr = mesh.triangles[t];
        Eigen::Vector2d q[3];
        double z[3];
        for (int k = 0; k < 3; ++k) {
          q[k] = cam.project(p3(tr[k]));
          z[k] = (cam.cam_from_world * p3(tr[k])).z();
        }
        auto edge = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& x) {
          return (b.x() - a.x()) * (x.y() - a.y()) - (b.y() - a.y()) * (x.x() - a.x());
        };
        const double area = edge(q[0], q[1], q[2]);
        if (std::abs(area) < 1e-9) continue;
        Eigen::Vector3d w(edge(q[1], q[2], pix) / area, edge(q[2], q[0], pix) / area,
                          edge(q[0], q[1], pix) / area);
        if (w.minCoeff() < -1e-9) continue;
        w = w.cwiseQuotient(Eigen::Vector3d(z[0], z[1], z[2]));
        bary = w / w.sum();
        tri = &tr;
        break;
      }
      if (!tri) continue;
      Eigen::Vector3d albedo = Eigen::Vector3d::Zero(), e_lit = albedo, e_unlit = albedo,
                      shadow_pos = albedo;
      for (int k = 0; k < 3; ++k) {
        const uint32_t u = (*tri)[k];
        const Eigen::Vector3d nu = n3(u);
        albedo += bary[k] * Eigen::Vector3d(mesh.colors[u][0], mesh.colors[u][1], mesh.colors[u][2]) / 255;
        e_lit += bary[k] * irradiance(light, p3(u), nu, 1).array().pow(1 / 2.2).matrix();
        e_unlit += bary[k] * irradiance(light, p3(u), nu, 0).array().pow(1 / 2.2).matrix();
        shadow_pos += bary[k] * (p3(u) + nu * kActorShadowOffsetM);
      }
      const double vis = map.visibility(shadow_pos, kActorShadowTaps);
      const Eigen::Vector3d want =
          (albedo.cwiseProduct(e_unlit + (e_lit - e_unlit) * vis) * 255).cwiseMax(0).cwiseMin(255);
      const uint8_t* g = views[c].color.data.data() +
                         (static_cast<size_t>(pix.y()) * cam.width + static_cast<size_t>(pix.x())) * 3;
      const Eigen::Vector3d got(g[0], g[1], g[2]);
      const double err = (got - want).cwiseAbs().maxCoeff();
      const int kind = vis > 0.99 ? 0 : vis < 0.01 ? 1 : 2;
      ++count[kind];
      err_sum[kind] += err;
      worst[kind] = std::max(worst[kind], err);
      vertex_sum += (got - Eigen::Vector3d(lit[v][0], lit[v][1], lit[v][2])).cwiseAbs().mean();
    }
  }
  const int n = count[0] + count[1] + count[2];
  std::printf("C++ light vs rendered pixel, worst channel: lit %d pixels max %.2f, shadowed %d "
              "max %.2f, penumbra %d max %.2f (mean %.2f); the vertices' ground-truth colours vs "
              "the pixel nearest each: mean %.2f\n",
              count[0], worst[0], count[1], worst[1], count[2], worst[2],
              err_sum[2] / std::max(1, count[2]), vertex_sum / n);
  ASSERT_GT(count[0], 100);
  ASSERT_GT(count[1], 3) << "the ball's shadow is not where the test needs it";
  ASSERT_GT(count[2], 3);
  EXPECT_LE(worst[0], 1.5);
  EXPECT_LE(worst[1], 1.5);
  // A shadow-map texel on the caster's outline rasterized differently, or llvmpipe's filter
  // weights, move a tap's comparison at the edge of the penumbra: rarely, by a few levels.
  EXPECT_LE(worst[2], 6.0);
  EXPECT_LE(err_sum[2] / count[2], 1.0);
  EXPECT_LT(vertex_sum / n, 1.0);
}

}  // namespace
}  // namespace mugen::studio
