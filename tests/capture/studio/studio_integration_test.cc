// The virtual studio's bars, on the shared glTF assets through the studio rigs in config/:
// rendered actor coverage against the ground-truth mesh projected through Camera::project and
// rasterised independently (tests/capture/studio/silhouette.h), walking feet, height, and
// RobotExpressive's rigid and skinned parts.
#include <gtest/gtest.h>

// Same configuration as capture/studio/tinygltf_impl.cc, which holds the implementation.
#define TINYGLTF_NO_STB_IMAGE_WRITE
#define TINYGLTF_NO_EXTERNAL_IMAGE
#include <tiny_gltf.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "capture/studio/sim_record.h"
#include "core/fileio.h"
#include "core/mesh.h"
#include "core/take.h"
#include "tests/capture/studio/silhouette.h"
#include "tests/support/test_support.h"

namespace mugen::studio {
namespace {

struct Coverage {
  double min_iou = 1, mean_iou = 0;
  int views = 0;
};

// Every frame set of a take: the ground-truth mask written by the renderer against the
// ground-truth PLY projected through the take's rig.
Coverage checkCoverage(const TakeReader& take) {
  Coverage cov;
  for (uint32_t f = 0; f < take.frameCount(); ++f) {
    const Mesh mesh = readPly(take.groundTruthMeshPath(f));
    for (const Camera& cam : take.rig().cameras) {
      const cv::Mat rendered =
          cv::imread(groundTruthMaskPath(take.dir(), cam.name, f), cv::IMREAD_GRAYSCALE);
      EXPECT_FALSE(rendered.empty()) << cam.name << " frame " << f;
      if (rendered.empty()) continue;
      const cv::Mat truth = test::projectMeshMask(mesh, cam);
      EXPECT_GT(cv::countNonZero(truth), 1000) << cam.name << " frame " << f << ": actor not in view";
      const double iou = test::maskIoU(rendered, truth);
      EXPECT_GE(iou, 0.99) << cam.name << " frame " << f;
      cov.min_iou = std::min(cov.min_iou, iou);
      cov.mean_iou += iou;
      ++cov.views;
    }
  }
  cov.mean_iou /= std::max(cov.views, 1);
  return cov;
}

struct Joints {
  std::vector<std::string> names;
  std::vector<Eigen::Vector3d> pos;
  int find(const std::string& part) const {
    for (size_t i = 0; i < names.size(); ++i)
      if (names[i].find(part) != std::string::npos) return static_cast<int>(i);
    return -1;
  }
};

Joints readJoints(const std::string& path) {
  const nlohmann::json j = readJsonFile(path);
  Joints out;
  for (const auto& e : j.at("joints")) {
    out.names.push_back(e.at("name").get<std::string>());
    const auto& p = e.at("position");
    out.pos.emplace_back(p[0].get<double>(), p[1].get<double>(), p[2].get<double>());
    EXPECT_GE(e.at("parent").get<int>(), -1);
  }
  return out;
}

TEST(StudioIntegration, SoldierWalkThroughEightCameras) {
  MUGEN_REQUIRE_SHARED(soldier, "gltf/Soldier.glb");
  test::TempDir tmp;
  SimRecordOptions o;
  o.actor = soldier;
  o.motion = "Walk";
  o.frames = 30;
  o.placement.height_m = 1.8;
  o.rig_path = test::sourceDir() + "/config/rig-studio8.json";
  o.out_dir = tmp.str("take");
  o.progress = false;
  const SimRecordResult r = recordSimTake(o);
  std::printf("Soldier Walk: %u sets x %zu cameras in %.1f s (%.2f sets/s, render %.2f s)\n",
              r.frame_sets, r.cameras, r.seconds, r.frame_sets_per_second, r.render_seconds);

  const TakeReader take(o.out_dir);
  ASSERT_EQ(take.frameCount(), 30u);
  ASSERT_EQ(take.cameraCount(), 8u);
  EXPECT_EQ(take.info().source, "sim");
  EXPECT_TRUE(take.info().has_ground_truth);
  for (size_t c = 0; c < 8; ++c) {
    const auto plate = take.background(c);
    ASSERT_TRUE(plate.has_value());
    // A room, not a flat colour: the plate's grey levels spread widely.
    const cv::Mat m(plate->height, plate->width, CV_8UC3, const_cast<uint8_t*>(plate->data.data()));
    cv::Scalar mean, stddev;
    cv::meanStdDev(m, mean, stddev);
    EXPECT_GT(stddev[0] + stddev[1] + stddev[2], 30) << take.rig().cameras[c].name;
  }

  const Coverage cov = checkCoverage(take);
  std::printf("Soldier Walk coverage IoU over %d views: min %.4f, mean %.4f\n", cov.views,
              cov.min_iou, cov.mean_iou);
  EXPECT_EQ(cov.views, 240);

  // Height, and the feet: the left-minus-right foot offset along the walking axis (the
  // principal horizontal direction of that offset) changes sign: each foot leads in turn.
  std::vector<Eigen::Vector2d> offsets;
  double min_h = 1e9, max_h = 0;
  for (uint32_t f = 0; f < take.frameCount(); ++f) {
    const Mesh mesh = readPly(take.groundTruthMeshPath(f));
    const Eigen::AlignedBox3f b = mesh.bounds();
    min_h = std::min<double>(min_h, b.max().z() - b.min().z());
    max_h = std::max<double>(max_h, b.max().z() - b.min().z());
    const Joints j = readJoints(take.groundTruthJointsPath(f));
    const int l = j.find("LeftFoot"), rf = j.find("RightFoot");
    ASSERT_GE(l, 0);
    ASSERT_GE(rf, 0);
    offsets.push_back((j.pos[l] - j.pos[rf]).head<2>());
  }
  std::printf("Soldier Walk height %.3f .. %.3f m\n", min_h, max_h);
  EXPECT_GE(min_h, 1.7);
  EXPECT_LE(max_h, 1.9);
  Eigen::Matrix2d cov2 = Eigen::Matrix2d::Zero();
  for (const auto& d : offsets) cov2 += d * d.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(cov2);
  const Eigen::Vector2d axis = es.eigenvectors().col(1);
  double lead_min = 1e9, lead_max = -1e9;
  int sign_changes = 0;
  for (size_t i = 0; i < offsets.size(); ++i) {
    const double s = offsets[i].dot(axis);
    lead_min = std::min(lead_min, s);
    lead_max = std::max(lead_max, s);
    if (i > 0 && (s > 0) != (offsets[i - 1].dot(axis) > 0)) ++sign_changes;
  }
  std::printf("Soldier Walk feet: lead %.3f .. %.3f m, %d changes of the leading foot\n",
              lead_min, lead_max, sign_changes);
  EXPECT_LT(lead_min, -0.15);
  EXPECT_GT(lead_max, 0.15);
  EXPECT_GE(sign_changes, 1);
}

// Vertex counts of the default scene's mesh instances, split by whether the node is skinned.
void countGltfVertices(const std::string& path, size_t* rigid, size_t* skinned) {
  tinygltf::TinyGLTF loader;
  tinygltf::Model model;
  std::string err, warn;
  ASSERT_TRUE(loader.LoadBinaryFromFile(&model, &err, &warn, path)) << err;
  *rigid = *skinned = 0;
  const int scene = model.defaultScene >= 0 ? model.defaultScene : 0;
  std::vector<int> stack(model.scenes[scene].nodes.begin(), model.scenes[scene].nodes.end());
  while (!stack.empty()) {
    const tinygltf::Node& n = model.nodes[stack.back()];
    stack.pop_back();
    for (int c : n.children) stack.push_back(c);
    if (n.mesh < 0) continue;
    size_t count = 0;
    for (const auto& p : model.meshes[n.mesh].primitives)
      if ((p.mode == TINYGLTF_MODE_TRIANGLES || p.mode == -1) && p.attributes.count("POSITION"))
        count += model.accessors[p.attributes.at("POSITION")].count;
    (n.skin >= 0 ? *skinned : *rigid) += count;
  }
}

TEST(StudioIntegration, RobotExpressiveWaveRigidAndSkinnedParts) {
  MUGEN_REQUIRE_SHARED(robot, "gltf/RobotExpressive.glb");
  size_t rigid = 0, skinned = 0;
  countGltfVertices(robot, &rigid, &skinned);
  ASSERT_GT(rigid, 0u) << "the asset should have rigidly animated parts";
  ASSERT_GT(skinned, 0u) << "the asset should have skinned parts";

  test::TempDir tmp;
  SimRecordOptions o;
  o.actor = robot;
  o.motion = "Wave";
  o.frames = 12;
  o.fps = 8;  // 1.5 s of the wave in 12 frame sets
  o.placement.height_m = 1.5;
  o.rig_path = test::sourceDir() + "/config/rig-studio4.json";
  o.out_dir = tmp.str("take");
  o.progress = false;
  recordSimTake(o);
  const TakeReader take(o.out_dir);
  ASSERT_EQ(take.frameCount(), 12u);

  // Every part is in the ground truth: the vertex count is the asset's, rigid and skinned.
  for (uint32_t f = 0; f < take.frameCount(); ++f) {
    const Mesh mesh = readPly(take.groundTruthMeshPath(f));
    EXPECT_EQ(mesh.vertexCount(), rigid + skinned) << "frame " << f;
    const Eigen::AlignedBox3f b = mesh.bounds();
    EXPECT_NEAR(b.max().z() - b.min().z(), 1.5, 0.15) << "frame " << f;
  }
  // ... and rendered: coverage agrees with the ground truth in every camera.
  const Coverage cov = checkCoverage(take);
  std::printf("RobotExpressive Wave coverage IoU over %d views: min %.4f, mean %.4f\n", cov.views,
              cov.min_iou, cov.mean_iou);

  // The waving arm moves: some hand joint travels far, and the silhouettes change with it.
  const Joints j0 = readJoints(take.groundTruthJointsPath(0));
  double best = 0;
  uint32_t best_frame = 0;
  std::string best_joint;
  for (uint32_t f = 1; f < take.frameCount(); ++f) {
    const Joints j = readJoints(take.groundTruthJointsPath(f));
    for (size_t i = 0; i < j.names.size(); ++i) {
      if (j.names[i].find("Hand") == std::string::npos && j.names[i].find("Palm") == std::string::npos)
        continue;
      const double d = (j.pos[i] - j0.pos[i]).norm();
      if (d > best) best = d, best_frame = f, best_joint = j.names[i];
    }
  }
  std::printf("RobotExpressive Wave: %s moves %.3f m (frame %u)\n", best_joint.c_str(), best,
              best_frame);
  EXPECT_GT(best, 0.2);
  size_t changed = 0;
  for (const Camera& cam : take.rig().cameras) {
    const cv::Mat a = cv::imread(groundTruthMaskPath(take.dir(), cam.name, 0), cv::IMREAD_GRAYSCALE);
    const cv::Mat b =
        cv::imread(groundTruthMaskPath(take.dir(), cam.name, best_frame), cv::IMREAD_GRAYSCALE);
    changed += cv::countNonZero(a != b);
  }
  EXPECT_GT(changed, 2000u);
}

}  // namespace
}  // namespace mugen::studio
