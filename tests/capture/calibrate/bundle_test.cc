#include "capture/calibrate/bundle.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "tests/capture/calibrate/synthetic.h"
#include "tests/support/cameras.h"

namespace mugen::calib {
namespace {

Camera testCamera() {
  Camera c = test::pinholeCamera("cam", 1024, 768, 880, 884, 515, 380);
  c.distortion = {-0.05, 0.013, 0.001, -0.0015, 0.002};
  c.cam_from_world.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  c.cam_from_world.translation() = Eigen::Vector3d(0.1, -0.2, 3.0);
  return c;
}

TEST(BundleAdjust, AnalyticJacobiansMatchFiniteDifferences) {
  const Camera cam = testCamera();
  Eigen::Isometry3d wb = Eigen::Isometry3d::Identity();
  wb.linear() = Eigen::AngleAxisd(-0.4, Eigen::Vector3d(0.3, -1, 0.2).normalized()).toRotationMatrix();
  wb.translation() = Eigen::Vector3d(-0.3, 0.2, 0.4);
  const Eigen::Vector3d x(0.35, 0.22, 0);
  Eigen::Vector2d px;
  Eigen::Matrix<double, 2, 15> jc;
  Eigen::Matrix<double, 2, 6> jb;
  projectWithJacobians(cam, wb, x, &px, &jc, &jb);
  EXPECT_NEAR((px - cam.project(wb * x)).norm(), 0, 1e-9);

  auto camStep = [&](int k, double h) {
    Camera c = cam;
    Eigen::Matrix<double, 15, 1> d = Eigen::Matrix<double, 15, 1>::Zero();
    d[k] = h;
    c.cam_from_world.linear() = rotationExp(d.head<3>()) * c.cam_from_world.linear();
    c.cam_from_world.translation() += d.segment<3>(3);
    c.fx += d[6], c.fy += d[7], c.cx += d[8], c.cy += d[9];
    c.distortion.k1 += d[10], c.distortion.k2 += d[11], c.distortion.p1 += d[12];
    c.distortion.p2 += d[13], c.distortion.k3 += d[14];
    return c.project(wb * x);
  };
  for (int k = 0; k < 15; ++k) {
    const double h = k < 6 ? 1e-6 : (k < 10 ? 1e-4 : 1e-7);
    const Eigen::Vector2d num = (camStep(k, h) - camStep(k, -h)) / (2 * h);
    EXPECT_NEAR((num - jc.col(k)).norm(), 0, 1e-4 * (1 + jc.col(k).norm())) << "camera param " << k;
  }
  auto boardStep = [&](int k, double h) {
    Eigen::Matrix<double, 6, 1> d = Eigen::Matrix<double, 6, 1>::Zero();
    d[k] = h;
    Eigen::Isometry3d b = wb;
    b.linear() = rotationExp(d.head<3>()) * b.linear();
    b.translation() += d.tail<3>();
    return cam.project(b * x);
  };
  for (int k = 0; k < 6; ++k) {
    const Eigen::Vector2d num = (boardStep(k, 1e-6) - boardStep(k, -1e-6)) / 2e-6;
    EXPECT_NEAR((num - jb.col(k)).norm(), 0, 1e-4 * (1 + jb.col(k).norm())) << "board param " << k;
  }
}

// The whole ring rig from perturbed poses and intrinsics: the adjustment must find the same
// minimum as when started at the truth (the optimizer's job), and that minimum must lie near the
// truth (what 0.1 px of corner noise allows).
TEST(BundleAdjust, RecoversRingRigFromPerturbedStart) {
  const Rig truth = synth::ringRig(8);
  const BoardSpec board = parseBoardSpec("checker:9x6:0.1");
  const auto poses = studio::calibrationPoses(truth, board, 16, 3, 2, "test");
  const auto obs = synth::observe(truth, board, poses, 0.1);
  BundleProblem p;
  p.cameras = truth.cameras;
  p.world_from_board = poses;
  p.board_fixed.assign(poses.size(), false);
  p.board_fixed[0] = true;
  p.board_points = board.objectPoints();
  std::vector<int> seen(poses.size(), 0);
  for (const auto& o : obs) ++seen[o.frame];
  for (size_t b = 0; b < poses.size(); ++b) ASSERT_GT(seen[b], 0) << "pose " << b;
  for (const auto& o : obs) p.observations.push_back({o.camera, static_cast<int>(o.frame), o.corners});
  BundleProblem from_truth = p;
  const BundleResult rt = bundleAdjust(from_truth, {.refine = RefineIntrinsics::kPinhole});
  EXPECT_TRUE(rt.converged);
  synth::perturb(&p);
  const BundleResult r = bundleAdjust(p, {.refine = RefineIntrinsics::kPinhole});
  std::printf("%d iterations, RMS %.3f -> %.4f px\n", r.iterations, r.initial_rms_px, r.final_rms_px);
  EXPECT_TRUE(r.converged);
  EXPECT_GT(r.initial_rms_px, 5);
  EXPECT_LT(r.final_rms_px, 0.15);  // 0.1 px per coordinate: 0.14 px per corner
  for (size_t c = 0; c < truth.cameras.size(); ++c) {
    const Camera& t = truth.cameras[c];
    const Camera& e = p.cameras[c];
    std::printf("%s: centre %.3f mm, rotation %.4f deg, focal %.4f %%, cx %.3f px\n", t.name.c_str(),
                1000 * (t.center() - e.center()).norm(),
                synth::rotationAngleDeg(t.cam_from_world.linear(), e.cam_from_world.linear()),
                100 * (e.fx / t.fx - 1), e.cx - t.cx);
    const Camera& m = from_truth.cameras[c];
    EXPECT_LT((m.center() - e.center()).norm(), 1e-6) << t.name;
    EXPECT_LT(std::abs(m.fx - e.fx), 1e-5) << t.name;
    EXPECT_LT(std::abs(m.cx - e.cx), 1e-5) << t.name;
    EXPECT_LT((t.center() - e.center()).norm(), 8e-3) << t.name;
    EXPECT_LT(synth::rotationAngleDeg(t.cam_from_world.linear(), e.cam_from_world.linear()), 0.1) << t.name;
    EXPECT_LT(std::abs(e.fx / t.fx - 1), 3e-3) << t.name;
    EXPECT_LT(std::abs(e.cx - t.cx), 1.5) << t.name;
  }
}

TEST(BundleAdjust, RejectsUnconstrainedCamera) {
  BundleProblem p;
  p.cameras = {testCamera(), testCamera()};
  p.cameras[1].name = "lonely";
  p.world_from_board = {Eigen::Isometry3d::Identity()};
  p.board_fixed = {true};
  p.board_points = {Eigen::Vector3d::Zero()};
  p.observations = {{0, 0, {Eigen::Vector2d(500, 400)}}};
  try {
    bundleAdjust(p);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.where(), "camera lonely");
  }
}

}  // namespace
}  // namespace mugen::calib
