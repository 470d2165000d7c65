// The reconstruction against the virtual studio's ground truth: takes recorded with
// `mugen-capture record --backend sim`, reconstructed, and compared with the posed actor's
// surface (ground_truth/frame_N.ply) the studio rendered.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>

#include "core/clip.h"
#include "core/take.h"
#include "preprocess/reconstruct/colour.h"
#include "preprocess/reconstruct/pipeline.h"
#include "tests/preprocess/reconstruct/surface_distance.h"
#include "tests/support/test_support.h"

namespace mugen::reconstruct {
namespace {

namespace fs = std::filesystem;

// MUGEN_CAPTURE_BIN overrides the recorder (a developer's build elsewhere).
std::string captureBin() {
  if (const char* env = std::getenv("MUGEN_CAPTURE_BIN")) return env;
  return test::binDir() + "/capture/mugen-capture";
}

// The virtual studio's recorder, or a skip when this build has none yet.
bool haveStudio() {
  std::string out;
  return fs::exists(captureBin()) &&
         test::runCommand(captureBin() + " record --help 2>&1", &out) == 0 &&
         out.find("--actor") != std::string::npos;
}

void recordTake(const test::TempDir& dir, const std::string& actor_args, int frames) {
  std::string out;
  ASSERT_EQ(test::runCommand(captureBin() + " make-rig --cameras 8 --out " + dir.str("rig.json") +
                                 " 2>&1",
                             &out),
            0)
      << out;
  ASSERT_EQ(test::runCommand(captureBin() + " record --backend sim " + actor_args +
                                 " --frames " + std::to_string(frames) + " --fps 5 --rig " +
                                 dir.str("rig.json") + " --out " + dir.str("take") +
                                 " --no-masks 2>&1",
                             &out),
            0)
      << out;
}

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1) + 0.5))];
}
double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

TEST(ReconstructStudioIntegration, SoldierWalkMatchesTheGroundTruthSurface) {
  MUGEN_REQUIRE_SHARED(soldier, "gltf/Soldier.glb");
  if (!haveStudio()) GTEST_SKIP() << "no virtual studio recorder in this build: " << captureBin();
  test::TempDir dir;
  recordTake(dir, "--actor " + soldier + " --motion Walk --height 1.75", 2);
  if (HasFatalFailure()) return;

  ReconstructOptions opt;
  opt.take_dir = dir.str("take");
  opt.out_path = dir.str("soldier.clip");
  opt.voxel_size = 0.005;
  opt.progress = false;
  const nlohmann::json report = reconstructTake(opt, ReconstructConfig{});
  const TakeReader take(dir.str("take"));
  ClipReader clip(dir.str("soldier.clip"));
  ASSERT_EQ(clip.frameCount(), 2u);
  std::vector<double> gt_to_rec, rec_to_gt;
  for (uint32_t i = 0; i < clip.frameCount(); ++i) {
    const ClipFrame f = clip.read(i);
    EXPECT_TRUE(f.mesh.isClosed()) << "frame " << i;
    EXPECT_EQ(f.mesh.connectedComponents(), 1) << "frame " << i;
    const Mesh gt = readPly(take.groundTruthMeshPath(f.source_frame));
    const test::NearestSurface rec_surface(f.mesh, 0.02), gt_surface(gt, 0.02);
    for (const auto& p : test::sampleSurface(gt, 20000))
      gt_to_rec.push_back(rec_surface.query(p).distance);
    for (const auto& p : test::sampleSurface(f.mesh, 20000))
      rec_to_gt.push_back(gt_surface.query(p).distance);
  }
  const double m1 = mean(gt_to_rec) * 1e3, p1 = percentile(gt_to_rec, 0.95) * 1e3;
  const double m2 = mean(rec_to_gt) * 1e3, p2 = percentile(rec_to_gt, 0.95) * 1e3;
  std::printf("Soldier Walk, 8 cameras, 5 mm: ground truth -> reconstruction mean %.2f mm "
              "(95th %.2f), reconstruction -> ground truth mean %.2f mm (95th %.2f); "
              "carve %.0f ms/frame\n",
              m1, p1, m2, p2, report["mean_ms_per_frame"]["carve"].get<double>());
  RecordProperty("gt_to_rec_mean_mm", std::to_string(m1));
  RecordProperty("gt_to_rec_p95_mm", std::to_string(p1));
  RecordProperty("rec_to_gt_mean_mm", std::to_string(m2));
  RecordProperty("rec_to_gt_p95_mm", std::to_string(p2));
  EXPECT_LE(m1, 10.0);
  EXPECT_LE(m2, 20.0);
  EXPECT_EQ(report["frames_closed"], 2);
  EXPECT_EQ(report["frames_single_component"], 2);
}

TEST(ReconstructStudioIntegration, BuiltinActorColoursMatchTheGroundTruth) {
  if (!haveStudio()) GTEST_SKIP() << "no virtual studio recorder in this build: " << captureBin();
  test::TempDir dir;
  recordTake(dir, "--actor builtin --motion wave --start 0.5", 1);
  if (HasFatalFailure()) return;
  ReconstructOptions opt;
  opt.take_dir = dir.str("take");
  opt.out_path = dir.str("builtin.clip");
  opt.voxel_size = 0.005;
  opt.progress = false;
  reconstructTake(opt, ReconstructConfig{});
  const TakeReader take(dir.str("take"));
  const ClipFrame f = ClipReader(dir.str("builtin.clip")).read(0);
  const Mesh gt = readPly(take.groundTruthMeshPath(f.source_frame));
  ASSERT_EQ(gt.colors.size(), gt.vertexCount()) << "ground truth without colours";
  const test::NearestSurface gt_surface(gt, 0.02);

  // Where at least one camera sees the true surface: its depth maps from the ground truth.
  std::vector<DepthMap> depths;
  for (const Camera& c : take.rig().cameras) depths.push_back(renderDepth(gt, c, 0.5));
  std::vector<double> err_abs, err_euclid;
  size_t unseen = 0;
  for (size_t v = 0; v < f.mesh.vertexCount(); ++v) {
    const test::SurfacePoint s = gt_surface.query(f.mesh.positions[v].cast<double>());
    const auto& tri = gt.triangles[s.triangle];
    const Eigen::Vector3d q = s.bary.x() * gt.positions[tri[0]].cast<double>() +
                              s.bary.y() * gt.positions[tri[1]].cast<double>() +
                              s.bary.z() * gt.positions[tri[2]].cast<double>();
    bool seen = false;
    for (size_t c = 0; c < depths.size() && !seen; ++c)
      seen = visibleIn(depths[c], take.rig().cameras[c], q, 0.01);
    if (!seen) {
      ++unseen;
      continue;
    }
    const Eigen::Vector3d truth = gt_surface.colourAt(s);
    const Eigen::Vector3d got(f.mesh.colors[v][0], f.mesh.colors[v][1], f.mesh.colors[v][2]);
    err_abs.push_back((got - truth).cwiseAbs().mean());
    err_euclid.push_back((got - truth).norm());
  }
  ASSERT_GT(err_abs.size(), f.mesh.vertexCount() / 2);
  std::printf("built-in actor: colour error mean %.2f per channel (95th %.2f), Euclidean RGB "
              "mean %.2f, over %zu vertices (%zu where no camera sees the truth)\n",
              mean(err_abs), percentile(err_abs, 0.95), mean(err_euclid), err_abs.size(), unseen);
  RecordProperty("colour_error_mean", std::to_string(mean(err_abs)));
  EXPECT_LE(mean(err_abs), 12.0);
}

}  // namespace
}  // namespace mugen::reconstruct
