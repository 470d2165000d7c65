#include "core/camera.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <opencv2/calib3d.hpp>
#include <random>

#include "core/camera_cv.h"
#include "core/error.h"
#include "tests/support/test_support.h"
#include "tests/support/cameras.h"

namespace mugen {
namespace {

// A camera 3 m from the origin looking roughly at it, with distortion like a real wide lens.
Camera testCamera(const Distortion& d = {-0.28, 0.09, 0.0012, -0.0007, -0.012}) {
  Camera c = test::pinholeCamera("cam00", 1280, 960, 1010.5, 1008.25, 641.3, 478.9);
  c.distortion = d;
  c.cam_from_world.linear() =
      (Eigen::AngleAxisd(0.3, Eigen::Vector3d(0.2, 1, 0.1).normalized()) *
       Eigen::AngleAxisd(-1.2, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  c.cam_from_world.translation() = Eigen::Vector3d(0.1, -0.4, 3.0);
  return c;
}

// Random world points in front of the camera whose image lies within the frame (plus a margin),
// where the distortion polynomial is still monotonic.
std::vector<Eigen::Vector3d> pointsInView(const Camera& c, int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(-0.55, 0.55), uy(-0.42, 0.42), uz(0.5, 8.0);
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < n; ++i) {
    const double z = uz(rng);
    pts.push_back(c.world_from_cam() * Eigen::Vector3d(ux(rng) * z, uy(rng) * z, z));
  }
  return pts;
}

TEST(Camera, ProjectAgreesWithOpenCvProjectPoints) {
  const Camera c = testCamera();
  const auto pts = pointsInView(c, 2000, 1);
  std::vector<cv::Point3d> cv_pts;
  for (const auto& p : pts) cv_pts.emplace_back(p.x(), p.y(), p.z());
  std::vector<cv::Point2d> cv_px;
  cv::projectPoints(cv_pts, rvecCv(c), tvecCv(c), cameraMatrixCv(c), distCoeffsCv(c), cv_px);
  double worst = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    Eigen::Vector2d px;
    ASSERT_TRUE(c.project(pts[i], &px));
    worst = std::max(worst, (px - Eigen::Vector2d(cv_px[i].x, cv_px[i].y)).norm());
  }
  std::printf("  2000 points: worst disagreement with cv::projectPoints %.3g px\n", worst);
  EXPECT_LT(worst, 1e-6) << "largest disagreement with cv::projectPoints in px";
  // The distortion must matter here, or the comparison proves little.
  Camera pinhole = c;
  pinhole.distortion = {};
  double moved = 0;
  for (const auto& p : pts) moved = std::max(moved, (pinhole.project(p) - c.project(p)).norm());
  EXPECT_GT(moved, 50);
}

TEST(Camera, DistortUndistortRoundTrip) {
  const Camera c = testCamera();
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> ux(-0.6, 0.6), uy(-0.45, 0.45);
  double worst = 0;
  for (int i = 0; i < 5000; ++i) {
    const Eigen::Vector2d u(ux(rng), uy(rng));
    worst = std::max(worst, (c.undistort(c.distort(u)) - u).norm());
  }
  std::printf("  5000 points: worst distort/undistort error %.3g (normalized), %.3g px\n", worst,
              worst * c.fx);
  EXPECT_LT(worst, 1e-9);  // normalized units; 1e-9 * fx ~ 1e-6 px
}

TEST(Camera, UndistortMatchesOpenCvUndistortPoints) {
  const Camera c = testCamera();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> px(0, 1280), py(0, 960);
  std::vector<cv::Point2d> in, out;
  for (int i = 0; i < 200; ++i) in.emplace_back(px(rng), py(rng));
  // OpenCV's own iteration stops early by default; ask for a tight one to compare to.
  cv::undistortPoints(in, out, cameraMatrixCv(c), distCoeffsCv(c), cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 200,
                                       1e-15));
  double worst = 0;
  for (size_t i = 0; i < in.size(); ++i) {
    const Eigen::Vector2d u =
        c.undistort(Eigen::Vector2d((in[i].x - c.cx) / c.fx, (in[i].y - c.cy) / c.fy));
    worst = std::max(worst, (u - Eigen::Vector2d(out[i].x, out[i].y)).norm() * c.fx);
  }
  std::printf("  undistort vs cv::undistortPoints: worst %.3g px\n", worst);
  EXPECT_LT(worst, 1e-6);  // px
}

TEST(Camera, ProjectUnprojectRoundTrip) {
  const Camera c = testCamera();
  const auto pts = pointsInView(c, 2000, 4);
  double worst_px = 0, worst_m = 0, worst_ray = 0;
  for (const auto& p : pts) {
    const Eigen::Vector2d px = c.project(p);
    const double depth = (c.cam_from_world * p).z();
    worst_m = std::max(worst_m, (c.unproject(px, depth) - p).norm());
    const Eigen::Vector3d ray = c.unprojectRay(px);
    EXPECT_NEAR(ray.norm(), 1, 1e-12);
    worst_ray = std::max(worst_ray, (ray - (p - c.center()).normalized()).norm());
    // Back again: a point along the ray projects to the same pixel.
    worst_px = std::max(worst_px, (c.project(c.center() + 2.5 * ray) - px).norm());
  }
  std::printf("  2000 points: worst reprojection %.3g px, unproject %.3g m, ray %.3g\n", worst_px,
              worst_m, worst_ray);
  EXPECT_LT(worst_px, 1e-6);
  EXPECT_LT(worst_m, 1e-6);
  EXPECT_LT(worst_ray, 1e-9);
}

TEST(Camera, ProjectReportsPointsBehind) {
  const Camera c = testCamera({});
  Eigen::Vector2d px(-1, -1);
  EXPECT_FALSE(c.project(c.world_from_cam() * Eigen::Vector3d(0.1, 0.2, -1), &px));
  EXPECT_TRUE(c.project(c.world_from_cam() * Eigen::Vector3d(0, 0, 2), &px));
  EXPECT_NEAR(px.x(), c.cx, 1e-9);
  EXPECT_NEAR(px.y(), c.cy, 1e-9);
  EXPECT_TRUE(c.inImage(px));
  EXPECT_FALSE(c.inImage({-1, 5}));
  EXPECT_TRUE(c.inImage({-1, 5}, 2));
}

TEST(Camera, CenterAndK) {
  const Camera c = testCamera();
  EXPECT_LT((c.cam_from_world * c.center()).norm(), 1e-12);
  const Eigen::Matrix3d k = c.K();
  EXPECT_EQ(k(0, 0), c.fx);
  EXPECT_EQ(k(1, 1), c.fy);
  EXPECT_EQ(k(0, 2), c.cx);
  EXPECT_EQ(k(1, 2), c.cy);
  EXPECT_EQ(k(2, 2), 1);
}

TEST(Camera, OpenCvConversionRoundTrip) {
  const Camera c = testCamera();
  const Camera back = cameraFromCv(c.name, {c.width, c.height}, cameraMatrixCv(c),
                                   distCoeffsCv(c), rvecCv(c), tvecCv(c), "test");
  EXPECT_EQ(back.width, c.width);
  EXPECT_DOUBLE_EQ(back.fx, c.fx);
  EXPECT_DOUBLE_EQ(back.cy, c.cy);
  EXPECT_DOUBLE_EQ(back.distortion.k3, c.distortion.k3);
  EXPECT_LT((back.cam_from_world.matrix() - c.cam_from_world.matrix()).cwiseAbs().maxCoeff(),
            1e-12);
  // A 3x3 matrix works as well as a Rodrigues vector; 4 coefficients mean k3 = 0; 8 with zero
  // extras are accepted.
  cv::Mat rm;
  cv::Rodrigues(rvecCv(c), rm);
  const cv::Mat d4 = (cv::Mat_<double>(4, 1) << 0.1, 0.01, 0.001, 0.002);
  const Camera m = cameraFromCv("m", {10, 10}, cameraMatrixCv(c), d4, rm, tvecCv(c), "test");
  EXPECT_LT((m.cam_from_world.linear() - c.cam_from_world.linear()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_EQ(m.distortion.k3, 0);
  EXPECT_EQ(m.distortion.p2, 0.002);
  cv::Mat d8 = cv::Mat::zeros(1, 8, CV_64F);
  d8.at<double>(0) = 0.5;
  EXPECT_EQ(cameraFromCv("m", {10, 10}, cameraMatrixCv(c), d8, rm, tvecCv(c), "t").distortion.k1,
            0.5);
}

using test::expectError;

TEST(Camera, CvConversionRejectsBadMatrices) {
  const Camera c = testCamera();
  const cv::Mat k = cameraMatrixCv(c), d = distCoeffsCv(c), r = rvecCv(c), t = tvecCv(c);
  const cv::Size s(c.width, c.height);
  cv::Mat kn = k.clone();
  kn.at<double>(0, 0) = std::nan("");
  expectError([&] { cameraFromCv("a", s, kn, d, r, t, "calib.yml"); },
              {"calib.yml", "camera matrix", "(0,0)", "not a finite"});
  expectError([&] { cameraFromCv("a", s, cv::Mat::eye(2, 2, CV_64F), d, r, t, "w"); },
              {"camera matrix", "expected 3x3"});
  cv::Mat ks = k.clone();
  ks.at<double>(0, 1) = 3;
  expectError([&] { cameraFromCv("a", s, ks, d, r, t, "w"); }, {"camera matrix", "skew"});
  expectError([&] { cameraFromCv("a", s, k, cv::Mat::zeros(1, 3, CV_64F), r, t, "w"); },
              {"distortion", "got 3"});
  cv::Mat d8 = cv::Mat::zeros(1, 8, CV_64F);
  d8.at<double>(6) = 0.1;
  expectError([&] { cameraFromCv("a", s, k, d8, r, t, "w"); }, {"distortion", "coefficient 6"});
  expectError([&] { cameraFromCv("a", s, k, d, cv::Mat::zeros(3, 3, CV_64F), t, "w"); },
              {"rotation", "singular"});
  expectError([&] { cameraFromCv("a", s, k, d, 2 * cv::Mat::eye(3, 3, CV_64F), t, "w"); },
              {"rotation", "not orthonormal"});
  expectError([&] { cameraFromCv("a", s, k, d, -cv::Mat::eye(3, 3, CV_64F), t, "w"); },
              {"rotation", "reflection"});
  expectError([&] { cameraFromCv("a", s, k, d, cv::Mat::zeros(2, 1, CV_64F), t, "w"); },
              {"rotation", "Rodrigues"});
  expectError([&] { cameraFromCv("a", s, k, d, r, cv::Mat::zeros(4, 1, CV_64F), "w"); },
              {"translation", "expected 3"});
  expectError([&] { cameraFromCv("a", s, k, d, r, cv::Mat(), "w"); }, {"translation", "missing"});
  expectError([&] { cameraFromCv("a", {0, 480}, k, d, r, t, "w"); }, {"width", "positive"});
}

TEST(Camera, ValidateNamesTheField) {
  Camera c = testCamera();
  EXPECT_NO_THROW(c.validate("rig.json"));
  auto bad = [&](auto mutate, std::initializer_list<std::string> parts) {
    Camera b = c;
    mutate(b);
    expectError([&] { b.validate("rig.json"); }, parts);
  };
  bad([](Camera& b) { b.fx = std::nan(""); }, {"rig.json", "cam00", "fx", "finite"});
  bad([](Camera& b) { b.fy = -5; }, {"fy", "positive"});
  bad([](Camera& b) { b.cy = INFINITY; }, {"cy", "finite"});
  bad([](Camera& b) { b.width = 0; }, {"width", "positive"});
  bad([](Camera& b) { b.height = -3; }, {"height", "positive"});
  bad([](Camera& b) { b.distortion.p2 = std::nan(""); }, {"distortion.p2"});
  bad([](Camera& b) { b.cam_from_world.linear()(0, 0) += 0.01; },
      {"cam_from_world.rotation", "orthonormal"});
  bad([](Camera& b) { b.cam_from_world.linear() *= -1; },
      {"cam_from_world.rotation", "reflection"});
  bad([](Camera& b) { b.cam_from_world.translation().x() = std::nan(""); },
      {"cam_from_world.translation", "finite"});
  bad([](Camera& b) { b.name.clear(); }, {"empty name"});
}

}  // namespace
}  // namespace mugen
