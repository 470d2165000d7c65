// The reconstruction against the virtual studio's ground truth: takes recorded through the
// studio rig config/rig-studio8.json (8 portrait cameras, 768x1024, in two tiers),
// reconstructed at 5 mm, and compared with the posed actor's surface (ground_truth/frame_N.ply)
// the studio rendered.
//
// Both comparisons are restricted to the part of the true surface at least one camera sees
// (a depth map of the ground-truth mesh per camera). The Soldier asset is a layered costume:
// about 40% of its surface area lies under other layers (the body inside the vest and pouches, the
// inner faces of open sheets) or on the floor (the soles), where no camera records anything and
// no reconstruction from images can put a surface. The numbers over the whole mesh are printed
// beside the bar's.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "capture/studio/sim_record.h"
#include "core/clip.h"
#include "core/take.h"
#include "preprocess/reconstruct/colour.h"
#include "preprocess/reconstruct/pipeline.h"
#include "tests/preprocess/reconstruct/surface_distance.h"
#include "tests/preprocess/reconstruct/truth_views.h"
#include "tests/support/test_support.h"

namespace mugen::reconstruct {
namespace {

namespace fs = std::filesystem;

std::string recordTake(const test::TempDir& dir, const std::string& actor,
                       const std::string& motion, double start_s, double height, uint32_t frames) {
  studio::SimRecordOptions o;
  o.actor = actor;
  o.motion = motion;
  o.start_s = start_s;
  o.placement.height_m = height;
  o.frames = frames;
  o.fps = 5;  // frames 0.2 s apart: different poses
  o.rig_path = test::sourceDir() + "/config/rig-studio8.json";
  o.out_dir = dir.str("take");
  o.masks = false;
  o.lit_ground_truth = true;
  o.progress = false;
  studio::recordSimTake(o);
  return o.out_dir;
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

TEST(ReconstructStudioIntegration, SoldierWalkAgainstTheGroundTruthSurface) {
  MUGEN_REQUIRE_SHARED(soldier, "gltf/Soldier.glb");
  test::TempDir dir;
  constexpr uint32_t kFrames = 2;
  const std::string take_dir = recordTake(dir, soldier, "Walk", 0, 1.75, kFrames);

  ReconstructOptions opt;
  opt.take_dir = take_dir;
  opt.out_path = dir.str("soldier.clip");
  opt.voxel_size = 0.005;
  opt.progress = false;
  const nlohmann::json report = reconstructTake(opt, ReconstructConfig{});
  const TakeReader take(take_dir);
  ClipReader clip(dir.str("soldier.clip"));
  ASSERT_EQ(clip.frameCount(), kFrames);
  std::vector<double> gt_to_rec, gt_to_rec_all, rec_to_gt;
  size_t samples = 0;
  for (uint32_t i = 0; i < clip.frameCount(); ++i) {
    const ClipFrame f = clip.read(i);
    EXPECT_TRUE(f.mesh.isClosed()) << "frame " << i;
    EXPECT_EQ(f.mesh.connectedComponents(), 1) << "frame " << i;
    const Mesh gt = readPly(take.groundTruthMeshPath(f.source_frame));
    const test::NearestSurface rec_surface(f.mesh, 0.02), gt_surface(gt, 0.02);
    const test::GroundTruthViews views(gt, take.rig().cameras);
    for (const auto& p : test::sampleSurface(gt, 20000)) {
      const double d = rec_surface.query(p).distance;
      gt_to_rec_all.push_back(d);
      if (views.seen(p)) gt_to_rec.push_back(d);
      ++samples;
    }
    for (const auto& p : test::sampleSurface(f.mesh, 20000))
      rec_to_gt.push_back(gt_surface.query(p).distance);
  }
  const double m1 = mean(gt_to_rec) * 1e3, p1 = percentile(gt_to_rec, 0.95) * 1e3;
  const double m2 = mean(rec_to_gt) * 1e3, p2 = percentile(rec_to_gt, 0.95) * 1e3;
  std::printf("Soldier Walk, 8 cameras, 5 mm: seen ground truth (%.0f%% of its area) -> "
              "reconstruction mean %.2f mm (95th %.2f); whole ground-truth mesh -> "
              "reconstruction mean %.2f mm (95th %.2f); reconstruction -> ground truth mean "
              "%.2f mm (95th %.2f); carve %.0f ms/frame\n",
              100.0 * gt_to_rec.size() / samples, m1, p1, mean(gt_to_rec_all) * 1e3,
              percentile(gt_to_rec_all, 0.95) * 1e3, m2, p2,
              report["mean_ms_per_frame"]["carve"].get<double>());
  RecordProperty("gt_to_rec_mean_mm", std::to_string(m1));
  RecordProperty("gt_to_rec_p95_mm", std::to_string(p1));
  RecordProperty("rec_to_gt_mean_mm", std::to_string(m2));
  RecordProperty("rec_to_gt_p95_mm", std::to_string(p2));
  // The bar for ground truth -> reconstruction is 10 mm: 9.92 mm on the two-tier portrait
  // rig with the vertices refined onto the silhouette cones (10.11 without; 11.6 on the rig
  // before; docs/reconstruction.md "Measured"). What remains is where the visual hull bridges
  // concavities (belt and pouches, crotch, armpits) that no camera's silhouette cuts.
  EXPECT_LE(m1, 10.0);
  EXPECT_LE(m2, 20.0);
  EXPECT_EQ(report["frames_closed"], kFrames);
  EXPECT_EQ(report["frames_single_component"], kFrames);
}

// The colour at a surface point of `mesh` (barycentric interpolation of its vertex colours).
Eigen::Vector3d colourAt(const Mesh& mesh, const test::SurfacePoint& s) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (int i = 0; i < 3; ++i) {
    const Rgb& v = mesh.colors[mesh.triangles[s.triangle][i]];
    c += s.bary[i] * Eigen::Vector3d(v[0], v[1], v[2]);
  }
  return c;
}

// The studio's pictures are lit (albedo x the light, docs/virtual-studio.md "Shading"), and no
// reconstruction from pictures can tell albedo from light. The ground truth is therefore the
// true surface in the colours the studio's light gives it (ground_truth/lit/, computed in C++
// from the renderer's own light model, capture/studio/lighting.h, and checked against rendered
// pixels by StudioRenderer.LitColoursInCppMatchTheRenderedPixels): independent of the pictures,
// of the cameras and of how the reconstruction picks them. Each reconstructed vertex is compared
// with the lit colour at the nearest point of the true surface, where at least one camera sees
// that point (depth maps of the ground-truth mesh). Printed beside it: the error against the
// albedo, and against the pixel of the most frontal camera that sees the true point (the rule
// the reconstruction colours by, hence not the bar).
TEST(ReconstructStudioIntegration, BuiltinActorColoursMatchTheGroundTruth) {
  test::TempDir dir;
  const std::string take_dir = recordTake(dir, "builtin", "wave", 0.5, 0, 1);
  ReconstructOptions opt;
  opt.take_dir = take_dir;
  opt.out_path = dir.str("builtin.clip");
  opt.voxel_size = 0.005;
  opt.progress = false;
  reconstructTake(opt, ReconstructConfig{});
  const TakeReader take(take_dir);
  const ClipFrame f = ClipReader(dir.str("builtin.clip")).read(0);
  const Mesh gt = readPly(take.groundTruthMeshPath(f.source_frame));
  const Mesh lit = readPly(studio::groundTruthLitMeshPath(take_dir, f.source_frame));
  ASSERT_EQ(gt.colors.size(), gt.vertexCount()) << "ground truth without colours";
  ASSERT_EQ(lit.colors.size(), gt.vertexCount()) << "lit ground truth without colours";
  ASSERT_EQ(lit.triangles, gt.triangles) << "the lit ground truth is another surface";
  const test::NearestSurface gt_surface(gt, 0.02);
  const auto& cams = take.rig().cameras;
  const test::GroundTruthViews views(gt, cams);
  std::vector<Image> images;
  for (size_t c = 0; c < cams.size(); ++c) {
    const Image img = *take.readImage(f.source_frame, c);
    images.push_back(img.format == PixelFormat::kRgb8 ? img : toRgb8(img));
  }

  std::vector<double> err, err_euclid, err_albedo, err_pixel;
  size_t unseen = 0;
  for (size_t v = 0; v < f.mesh.vertexCount(); ++v) {
    const test::SurfacePoint s = gt_surface.query(f.mesh.positions[v].cast<double>());
    const auto& tri = gt.triangles[s.triangle];
    const Eigen::Vector3d a = gt.positions[tri[0]].cast<double>();
    const Eigen::Vector3d b = gt.positions[tri[1]].cast<double>();
    const Eigen::Vector3d c = gt.positions[tri[2]].cast<double>();
    const Eigen::Vector3d q = s.bary.x() * a + s.bary.y() * b + s.bary.z() * c;
    if (!views.seen(q)) {
      ++unseen;
      continue;
    }
    const Eigen::Vector3d got(f.mesh.colors[v][0], f.mesh.colors[v][1], f.mesh.colors[v][2]);
    const Eigen::Vector3d truth = colourAt(lit, s);
    err.push_back((got - truth).cwiseAbs().mean());
    err_euclid.push_back((got - truth).norm());
    err_albedo.push_back((got - colourAt(gt, s)).cwiseAbs().mean());

    const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
    int best = -1;
    double best_cos = 0.2;
    for (size_t k = 0; k < cams.size(); ++k) {
      if (!visibleIn(views.depths[k], cams[k], q, 0.005)) continue;
      const double cosang = std::abs(n.dot((cams[k].center() - q).normalized()));
      if (cosang > best_cos) best_cos = cosang, best = static_cast<int>(k);
    }
    if (best < 0) continue;
    Eigen::Vector2d px;
    cams[best].project(q, &px);
    const Image& img = images[best];
    const int x = std::clamp(static_cast<int>(std::lround(px.x())), 0, img.width - 1);
    const int y = std::clamp(static_cast<int>(std::lround(px.y())), 0, img.height - 1);
    const uint8_t* t = img.data.data() + (static_cast<size_t>(y) * img.width + x) * 3;
    err_pixel.push_back((got - Eigen::Vector3d(t[0], t[1], t[2])).cwiseAbs().mean());
  }
  ASSERT_GT(err.size(), f.mesh.vertexCount() / 2);
  std::printf("built-in actor: colour error against the lit ground truth mean %.2f per channel "
              "(95th %.2f), Euclidean RGB mean %.2f, over %zu vertices (%zu where no camera sees "
              "the truth); against the unlit albedo %.2f; against the most frontal camera's pixel "
              "%.2f (95th %.2f)\n",
              mean(err), percentile(err, 0.95), mean(err_euclid), err.size(), unseen,
              mean(err_albedo), mean(err_pixel), percentile(err_pixel, 0.95));
  RecordProperty("colour_error_mean", std::to_string(mean(err)));
  RecordProperty("colour_error_p95", std::to_string(percentile(err, 0.95)));
  RecordProperty("colour_error_vs_albedo_mean", std::to_string(mean(err_albedo)));
  RecordProperty("colour_error_vs_pixel_mean", std::to_string(mean(err_pixel)));
  EXPECT_LE(mean(err), 12.0);
  // Colour samples at the silhouettes' outlines are taken from inside (colour.rim_px): without
  // that the outline's pixels, which mix the actor with the background, made the 95th
  // percentile 37.7 (mean 5.42); with it 14.3 (mean 2.97).
  EXPECT_LE(percentile(err, 0.95), 20.0);
}

}  // namespace
}  // namespace mugen::reconstruct
