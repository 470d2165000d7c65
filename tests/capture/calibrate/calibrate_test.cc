// The calibration solvers on synthetic detections (exact projections plus noise), and the
// errors for bad input: images without the board, a spec of the wrong size, a camera that never
// sees the board, one that cannot be connected to the rest, no floor pose.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "capture/calibrate/extrinsics.h"
#include "capture/calibrate/intrinsics.h"
#include "capture/studio/board_render.h"
#include "core/error.h"
#include "core/take.h"
#include "tests/capture/calibrate/synthetic.h"
#include "tests/support/test_support.h"

namespace mugen::calib {
namespace {

const BoardSpec kBoard = parseBoardSpec("checker:9x6:0.1");

std::vector<Camera> intrinsicsOnly(const Rig& rig) {
  std::vector<Camera> out = rig.cameras;
  for (Camera& c : out) c.cam_from_world = Eigen::Isometry3d::Identity();
  return out;
}

// Runs `f`, expecting a mugen::Error; returns it.
template <typename F>
Error expectError(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e;
  }
  ADD_FAILURE() << "no mugen::Error";
  return Error("", "");
}

// solveExtrinsics' error on the 8-camera ring's observations (12 board poses) less those `drop`
// selects.
template <typename Drop>
Error extrinsicsErrorWithout(Drop drop) {
  const Rig truth = synth::ringRig(8);
  const auto poses = studio::calibrationPoses(truth, kBoard, 12, 4, 2, "test");
  auto obs = synth::observe(truth, kBoard, poses, 0.1);
  std::erase_if(obs, drop);
  return expectError([&] {
    solveExtrinsics(intrinsicsOnly(truth), kBoard, obs, static_cast<uint32_t>(poses.size()), {});
  });
}

TEST(Extrinsics, SolvesRingRigFromDetections) {
  const Rig truth = synth::ringRig(8);
  const auto poses = studio::calibrationPoses(truth, kBoard, 16, 4, 2, "test");
  const auto obs = synth::observe(truth, kBoard, poses, 0.1);
  ExtrinsicsOptions o;
  o.refine = RefineIntrinsics::kNone;
  const ExtrinsicsResult r =
      solveExtrinsics(intrinsicsOnly(truth), kBoard, obs, static_cast<uint32_t>(poses.size()), o);
  EXPECT_LT(r.rms_px, 0.15);  // 0.1 px per coordinate: 0.14 px per corner
  for (size_t c = 0; c < truth.cameras.size(); ++c) {
    EXPECT_LT((r.rig.cameras[c].center() - truth.cameras[c].center()).norm(), 2e-3)
        << truth.cameras[c].name;
    EXPECT_LT(synth::rotationAngleDeg(r.rig.cameras[c].cam_from_world.linear(),
                                     truth.cameras[c].cam_from_world.linear()),
              0.03);
    EXPECT_FALSE(r.cameras[c].initialized_from.empty());
    EXPECT_FALSE(r.cameras[c].shares_with.empty());
  }
  EXPECT_EQ(r.cameras.size(), 8u);
  for (size_t i = 0; i < 8; ++i)
    for (size_t j = 0; j < 8; ++j) EXPECT_EQ(r.shared_views[i][j], r.shared_views[j][i]);
  EXPECT_EQ(r.cameras[0].views, static_cast<int>(std::count_if(
      obs.begin(), obs.end(), [](const RigObservation& o) { return o.camera == 0; })));
}

TEST(Extrinsics, DropsAViewThatDoesNotFit) {
  const Rig truth = synth::ringRig(8);
  const auto poses = studio::calibrationPoses(truth, kBoard, 16, 4, 2, "test");
  auto obs = synth::observe(truth, kBoard, poses, 0.1);
  // One view's corners all pulled 3 px one way and scaled about their centre: a detection of
  // the wrong board, or a frame that was not synchronized.
  RigObservation* bad = nullptr;
  for (RigObservation& o : obs)
    if (o.frame == 5) bad = &o;
  ASSERT_NE(bad, nullptr);
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& c : bad->corners) mean += c;
  mean /= bad->corners.size();
  for (auto& c : bad->corners) c = mean + 1.02 * (c - mean) + Eigen::Vector2d(3, 0);
  ExtrinsicsOptions o;
  o.refine = RefineIntrinsics::kNone;
  const ExtrinsicsResult r =
      solveExtrinsics(intrinsicsOnly(truth), kBoard, obs, static_cast<uint32_t>(poses.size()), o);
  EXPECT_EQ(r.cameras[bad->camera].rejected, 1);
  EXPECT_LT(r.rms_px, 0.15);
  for (size_t c = 0; c < truth.cameras.size(); ++c)
    EXPECT_LT((r.rig.cameras[c].center() - truth.cameras[c].center()).norm(), 2e-3)
        << truth.cameras[c].name;
}

TEST(Intrinsics, WarnsWhenCornersMissTheImageEdges) {
  const Rig rig = synth::ringRig(1);
  const Camera truth = rig.cameras[0];
  std::vector<BoardView> views;
  for (int v = 0; v < 6; ++v) {
    Eigen::Isometry3d cb = Eigen::Isometry3d::Identity();
    cb.linear() = Eigen::AngleAxisd(0.15 * v - 0.4, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix();
    cb.translation() = Eigen::Vector3d(-0.4, -0.25, 3.0);  // small, in the middle of the picture
    Camera posed = truth;
    posed.cam_from_world = cb;
    BoardView bv{"view" + std::to_string(v), {}};
    for (const auto& p : kBoard.objectPoints()) bv.corners.push_back(posed.project(p));
    views.push_back(bv);
  }
  IntrinsicsOptions o;
  o.camera_name = "cam00";
  const IntrinsicsResult r = calibrateFromViews(views, truth.width, truth.height, kBoard, o);
  ASSERT_FALSE(r.warnings.empty());
  EXPECT_NE(r.warnings[0].find("do not cover the image edges: left"), std::string::npos)
      << r.warnings[0];
  EXPECT_LT(r.grid_coverage, 0.5);
}

TEST(Extrinsics, CameraThatNeverSeesTheBoardIsNamed) {
  const Error e = extrinsicsErrorWithout([](const RigObservation& o) { return o.camera == 3; });
  EXPECT_EQ(e.where(), "camera cam03");
  EXPECT_NE(e.why().find("never sees the board"), std::string::npos) << e.why();
}

TEST(Extrinsics, CameraNotConnectedToTheRigIsNamed) {
  const Rig truth = synth::ringRig(8);
  auto poses = studio::calibrationPoses(truth, kBoard, 12, 4, 2, "test");
  auto obs = synth::observe(truth, kBoard, poses, 0.1);
  // cam05 only ever sees a board no other camera sees.
  std::erase_if(obs, [](const RigObservation& o) { return o.camera == 5; });
  const Camera& c5 = truth.cameras[5];
  Eigen::Isometry3d cam_from_board = Eigen::Isometry3d::Identity();
  cam_from_board.translation() = Eigen::Vector3d(-0.4, -0.25, 1.4);
  poses.push_back(c5.world_from_cam() * cam_from_board);
  RigObservation o{5, static_cast<uint32_t>(poses.size() - 1), {}};
  for (const auto& p : kBoard.objectPoints()) o.corners.push_back(c5.project(poses.back() * p));
  obs.push_back(o);
  const Error e = expectError([&] {
    solveExtrinsics(intrinsicsOnly(truth), kBoard, obs, static_cast<uint32_t>(poses.size()), {});
  });
  EXPECT_EQ(e.where(), "camera cam05");
  EXPECT_NE(e.why().find("never together"), std::string::npos) << e.why();
}

TEST(Extrinsics, MissingFloorPoseIsNamed) {
  const Error e = extrinsicsErrorWithout([](const RigObservation& o) { return o.frame == 0; });
  EXPECT_EQ(e.where(), "frame set 0 (floor)");
}

TEST(Intrinsics, RecoversCameraFromSyntheticViews) {
  const Rig rig = synth::ringRig(1);
  Camera truth = rig.cameras[0];
  truth.cx += 4;
  truth.cy -= 3;
  truth.distortion.p1 = 0.0007;
  std::vector<BoardView> views;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> noise(0, 0.05);
  for (int v = 0; v < 12; ++v) {
    Eigen::Isometry3d cb = Eigen::Isometry3d::Identity();
    cb.linear() = (Eigen::AngleAxisd(0.6 * u(rng), Eigen::Vector3d::UnitX()) *
                   Eigen::AngleAxisd(0.6 * u(rng), Eigen::Vector3d::UnitY()))
                      .toRotationMatrix();
    cb.translation() = Eigen::Vector3d(0.35 * u(rng) - 0.4, 0.25 * u(rng) - 0.25, 1.6 + 0.3 * u(rng));
    BoardView bv{"view" + std::to_string(v), {}};
    for (const auto& p : kBoard.objectPoints()) {
      Camera posed = truth;
      posed.cam_from_world = cb;
      bv.corners.push_back(posed.project(p) + Eigen::Vector2d(noise(rng), noise(rng)));
    }
    views.push_back(bv);
  }
  IntrinsicsOptions o;
  o.camera_name = "cam00";
  const IntrinsicsResult r = calibrateFromViews(views, truth.width, truth.height, kBoard, o);
  EXPECT_LT(r.rms_px, 0.08);  // 0.05 px per coordinate
  EXPECT_LT(std::abs(r.camera.fx / truth.fx - 1), 2e-3);
  EXPECT_LT(std::abs(r.camera.cx - truth.cx), 1.0);
  EXPECT_LT(std::abs(r.camera.cy - truth.cy), 1.0);
  EXPECT_EQ(r.used_views, 12);
  EXPECT_EQ(r.camera.name, "cam00");
}

// Images written as the intrinsics command reads them.
void writePng(const std::string& path, const Image& rgb) {
  cv::Mat m(rgb.height, rgb.width, CV_8UC3, const_cast<uint8_t*>(rgb.data.data()));
  ASSERT_TRUE(cv::imwrite(path, m));
}

Camera smallCamera() {
  Rig r = synth::ringRig(1, 640, 480);
  Camera c = r.cameras[0];
  c.name = "side";
  c.cam_from_world = Eigen::Isometry3d::Identity();
  return c;
}

TEST(Intrinsics, ImagesWithoutTheBoardNameTheCamera) {
  test::TempDir dir;
  std::filesystem::create_directories(dir.str("side"));
  const Camera cam = smallCamera();
  for (int i = 0; i < 4; ++i) {
    Image img;
    img.width = cam.width;
    img.height = cam.height;
    img.data.assign(img.expectedSize(), static_cast<uint8_t>(60 + 30 * i));
    writePng(dir.str("side/view_" + std::to_string(i) + ".png"), img);
  }
  IntrinsicsOptions o;
  o.camera_name = "side";
  o.progress = false;
  const Error e = expectError([&] { calibrateIntrinsicsFromImages(dir.str("side"), kBoard, o); });
  EXPECT_EQ(e.where(), "camera side");
  EXPECT_NE(e.why().find("found in 0 of 4 images"), std::string::npos) << e.why();
  const Error empty = expectError([&] { calibrateIntrinsicsFromImages(dir.str(), kBoard, o); });
  EXPECT_NE(empty.why().find("no images"), std::string::npos) << empty.why();
}

TEST(Intrinsics, BoardSpecOfTheWrongSizeIsExplained) {
  test::TempDir dir;
  std::filesystem::create_directories(dir.str("side"));
  const Camera cam = smallCamera();
  studio::BoardRenderer renderer(cam);
  for (int i = 0; i < 4; ++i) {
    Image img;
    img.width = cam.width;
    img.height = cam.height;
    img.data.assign(img.expectedSize(), 118);
    Eigen::Isometry3d cb = Eigen::Isometry3d::Identity();
    cb.linear() = Eigen::AngleAxisd(0.2 * i - 0.3, Eigen::Vector3d::UnitY()).toRotationMatrix();
    cb.translation() = Eigen::Vector3d(-0.4 + 0.03 * i, -0.25, 1.7);
    renderer.draw(kBoard, cb, img);
    writePng(dir.str("side/view_" + std::to_string(i) + ".png"), img);
  }
  IntrinsicsOptions o;
  o.camera_name = "side";
  o.progress = false;
  o.min_views = 3;
  for (const char* spec : {"checker:7x4:0.1", "checker:11x6:0.1"}) {
    const Error e = expectError([&] {
      calibrateIntrinsicsFromImages(dir.str("side"), parseBoardSpec(spec), o);
    });
    EXPECT_EQ(e.where(), "camera side");
    EXPECT_TRUE(e.why().find("more squares than the spec") != std::string::npos ||
                e.why().find("No image shows a board of this size") != std::string::npos)
        << spec << ": " << e.why();
    std::printf("%s: %s\n", spec, e.why().c_str());
  }
}

// A small take through three cameras, one of them turned to the ceiling.
TEST(Extrinsics, TakeWithACameraThatNeverSeesTheBoard) {
  test::TempDir dir;
  studio::RingRigSpec spec = synth::ringSpec();
  spec.cameras = 3;
  spec.width = 640;
  spec.height = 480;
  Rig rig = studio::makeRingRig(spec);
  Camera& up = rig.cameras[2];
  const Eigen::Vector3d c = up.center();
  up.cam_from_world.linear() = Eigen::Matrix3d::Identity();  // looking straight up
  up.cam_from_world.translation() = -(up.cam_from_world.linear() * c);
  const std::vector<Eigen::Isometry3d> poses = {kBoard.worldFromFloorBoard()};
  TakeInfo info;
  info.source = "sim";
  for (const Camera& cam : rig.cameras)
    info.cameras.push_back({cam.name, "sim:" + cam.name, cam.width, cam.height});
  {
    TakeWriter w(dir.str("take"), rig, info);
    std::vector<std::optional<Image>> images;
    for (const Camera& cam : rig.cameras) {
      Image img;
      img.width = cam.width;
      img.height = cam.height;
      img.data.assign(img.expectedSize(), 118);
      studio::BoardRenderer(cam).draw(kBoard, poses[0], img);
      images.push_back(img);
    }
    w.writeSet(0, 0, images);
    w.finish();
  }
  ExtrinsicsOptions o;
  o.progress = false;
  const Error e = expectError([&] {
    calibrateExtrinsics(dir.str("take"), kBoard, intrinsicsOnly(rig), o);
  });
  EXPECT_EQ(e.where(), "camera cam02");
  EXPECT_NE(e.why().find("never sees the 9x6 board in any of the 1 frame sets"), std::string::npos)
      << e.why();
}

}  // namespace
}  // namespace mugen::calib
