// The studio renderer against geometry whose projection is known: a test actor (an ellipsoid
// body standing on the floor) seen through a ring rig with lens distortion. The rendered mask
// must agree with the mesh projected through Camera::project and rasterised independently.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "capture/studio/lens.h"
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

}  // namespace
}  // namespace mugen::studio
