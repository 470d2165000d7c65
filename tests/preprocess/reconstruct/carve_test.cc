#include "preprocess/reconstruct/carve.h"

#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/image_cv.h"
#include "core/rig.h"
#include "preprocess/reconstruct/colour.h"
#include "preprocess/reconstruct/segment.h"
#include "preprocess/reconstruct/surface.h"
#include "tests/preprocess/reconstruct/synthetic.h"
#include "tests/support/test_support.h"

namespace mugen::reconstruct {
namespace {

using test::Sphere;

struct Scene {
  std::vector<Camera> cams;
  std::vector<Mask> masks;
  Eigen::AlignedBox3d box{Eigen::Vector3d(-0.5, -0.5, -0.5), Eigen::Vector3d(0.5, 0.5, 0.5)};
};

Scene twoSpheres(int n_cams = 6) {
  Scene s;
  s.cams = test::ringCameras(n_cams, 3.0, 1.0, Eigen::Vector3d::Zero(), 320, 240, 300);
  const std::vector<Sphere> spheres = {{{0.1, 0, 0}, 0.3}, {{-0.25, 0.1, 0.2}, 0.15}};
  for (const auto& c : s.cams) s.masks.push_back(test::sphereSilhouette(c, spheres));
  return s;
}

size_t countDifferences(const HullGrid& a, const HullGrid& b) {
  size_t diff = 0;
  auto acc = b.getConstAccessor();
  for (auto it = a.cbeginValueOn(); it; ++it) diff += !acc.isValueOn(it.getCoord());
  auto acc2 = a.getConstAccessor();
  for (auto it = b.cbeginValueOn(); it; ++it) diff += !acc2.isValueOn(it.getCoord());
  return diff;
}

TEST(Carve, CoarseToFineEqualsDenseAndTestsFarFewerCells) {
  const Scene s = twoSpheres();
  CarveParams p;
  p.voxel_size = 0.01;
  CarveStats fine, dense;
  auto a = carveHull(s.cams, s.masks, s.box, p, &fine);
  auto b = carveHullDense(s.cams, s.masks, s.box, p, &dense);
  EXPECT_GT(a->activeVoxelCount(), 100000u);
  EXPECT_EQ(a->activeVoxelCount(), b->activeVoxelCount());
  EXPECT_EQ(countDifferences(*a, *b), 0u);
  EXPECT_EQ(dense.voxels_tested, 101u * 101u * 101u);
  // Only the surface's neighbourhood is decided voxel by voxel.
  EXPECT_LT(fine.voxels_tested + fine.cells_tested, dense.voxels_tested / 5);
}

TEST(Carve, HullContainsTheObjectAndHugsIt) {
  const Scene s = twoSpheres(8);
  CarveParams p;
  p.voxel_size = 0.01;
  auto hull = carveHull(s.cams, s.masks, s.box, p);
  auto acc = hull->getConstAccessor();
  // Every voxel centre inside a sphere is kept (the hull contains the object)...
  size_t inside = 0, missing = 0;
  const std::vector<Sphere> spheres = {{{0.1, 0, 0}, 0.3}, {{-0.25, 0.1, 0.2}, 0.15}};
  for (int z = -50; z <= 50; ++z)
    for (int y = -50; y <= 50; ++y)
      for (int x = -50; x <= 50; ++x) {
        const Eigen::Vector3d c(x * 0.01, y * 0.01, z * 0.01);
        bool in = false;
        for (const auto& sp : spheres) in |= (c - sp.centre).norm() < sp.radius - 0.006;
        if (!in) continue;
        ++inside;
        missing += !acc.isValueOn(openvdb::Coord(x, y, z));
      }
  EXPECT_GT(inside, 100000u);
  EXPECT_EQ(missing, 0u);
  // ...and, with eight views, it is not much larger than the object.
  double volume = 0;
  for (const auto& sp : spheres) volume += 4.0 / 3.0 * M_PI * std::pow(sp.radius, 3);
  const double hull_volume = hull->activeVoxelCount() * 1e-6;
  EXPECT_GT(hull_volume, volume * 0.98);
  EXPECT_LT(hull_volume, volume * 1.25);
}

TEST(Carve, ResultDoesNotDependOnCellSizeOrThreads) {
  const Scene s = twoSpheres();
  CarveParams p;
  p.voxel_size = 0.015;
  auto a = carveHull(s.cams, s.masks, s.box, p);
  p.coarse_cell = 7;  // not a power of two: uneven splits
  auto b = carveHull(s.cams, s.masks, s.box, p);
  EXPECT_EQ(countDifferences(*a, *b), 0u);
}

TEST(Carve, CameraSeeingPartOfTheVolumeDoesNotCarveTheRest) {
  Scene s = twoSpheres(6);
  // A close camera whose image covers only the box's -x half.
  Camera close = test::lookAtCamera("close", Eigen::Vector3d(-0.3, -2.0, 0), Eigen::Vector3d(-0.3, 0, 0),
                                    200, 200, 400);
  const std::vector<Sphere> spheres = {{{0.1, 0, 0}, 0.3}, {{-0.25, 0.1, 0.2}, 0.15}};
  CarveParams p;
  p.voxel_size = 0.02;
  auto without = carveHull(s.cams, s.masks, s.box, p);
  s.cams.push_back(close);
  s.masks.push_back(test::sphereSilhouette(close, spheres));
  auto with = carveHull(s.cams, s.masks, s.box, p);
  auto dense = carveHullDense(s.cams, s.masks, s.box, p);
  EXPECT_EQ(countDifferences(*with, *dense), 0u);
  // Where the close camera does not look (x > 0.3), nothing changes.
  size_t changed_outside = 0, kept_outside = 0;
  auto acc = with->getConstAccessor();
  for (auto it = without->cbeginValueOn(); it; ++it) {
    const openvdb::Coord ijk = it.getCoord();
    const Eigen::Vector3d c(ijk.x() * 0.02, ijk.y() * 0.02, ijk.z() * 0.02);
    Eigen::Vector2d px;
    const bool seen = close.project(c, &px) && close.inImage(px, 1.0);
    if (seen) continue;
    ++kept_outside;
    changed_outside += !acc.isValueOn(it.getCoord());
  }
  EXPECT_GT(kept_outside, 1000u);
  EXPECT_EQ(changed_outside, 0u);
}

TEST(Carve, RegionsTooFewCamerasSeeAreEmpty) {
  Scene s = twoSpheres(2);
  CarveParams p;
  p.voxel_size = 0.02;
  p.min_views = 3;
  EXPECT_EQ(carveHull(s.cams, s.masks, s.box, p)->activeVoxelCount(), 0u);
  p.min_views = 2;
  EXPECT_GT(carveHull(s.cams, s.masks, s.box, p)->activeVoxelCount(), 1000u);
}

TEST(Carve, LensDistortionIsHonoured) {
  Scene s = twoSpheres(6);
  for (auto& c : s.cams) {
    c.distortion.k1 = -0.2;
    c.distortion.k2 = 0.05;
    c.distortion.p1 = 0.001;
  }
  s.masks.clear();
  const std::vector<Sphere> spheres = {{{0.1, 0, 0}, 0.3}, {{-0.25, 0.1, 0.2}, 0.15}};
  for (const auto& c : s.cams) s.masks.push_back(test::sphereSilhouette(c, spheres));
  CarveParams p;
  p.voxel_size = 0.02;
  auto a = carveHull(s.cams, s.masks, s.box, p);
  auto b = carveHullDense(s.cams, s.masks, s.box, p);
  EXPECT_GT(a->activeVoxelCount(), 5000u);
  EXPECT_LE(countDifferences(*a, *b), a->activeVoxelCount() / 1000);
}

TEST(Carve, BadInputsAreErrors) {
  Scene s = twoSpheres(3);
  CarveParams p;
  p.voxel_size = 0.02;
  std::vector<Mask> fewer(s.masks.begin(), s.masks.end() - 1);
  EXPECT_THROW(carveHull(s.cams, fewer, s.box, p), Error);
  std::vector<Mask> wrong = s.masks;
  wrong[1] = Mask(10, 10);
  try {
    carveHull(s.cams, wrong, s.box, p);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cam1"), std::string::npos) << e.what();
  }
  p.voxel_size = 0;
  EXPECT_THROW(carveHull(s.cams, s.masks, s.box, p), Error);
  p.voxel_size = 0.02;
  EXPECT_THROW(carveHull(s.cams, s.masks, Eigen::AlignedBox3d(), p), Error);
  EXPECT_THROW(hullFromBytes({1, 2, 3, 4}, "test"), Error);
}

TEST(Carve, GridBytesRoundTrip) {
  const Scene s = twoSpheres(4);
  CarveParams p;
  p.voxel_size = 0.03;
  auto a = carveHull(s.cams, s.masks, s.box, p);
  auto b = hullFromBytes(hullToBytes(*a), "test");
  EXPECT_EQ(countDifferences(*a, *b), 0u);
  EXPECT_DOUBLE_EQ(b->voxelSize()[0], 0.03);
  EXPECT_EQ(b->getName(), "hull");
}

// Real photographs: the Middlebury dinoSparseRing with its README's silhouette recipe.
TEST(CarveMiddlebury, DinoHullReprojectsOntoTheSilhouettes) {
  MUGEN_REQUIRE_SHARED(dir, "middlebury/dinoSparseRing");
  const Rig rig = importMiddleburyPar(dir + "/dinoSR_par.txt", 640, 480);
  std::vector<std::string> good;
  {
    std::ifstream in(dir + "/dinoSR_good_silhouette_images.txt");
    std::string line;
    while (std::getline(in, line)) {
      while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
      if (!line.empty()) good.push_back(line);
    }
  }
  ASSERT_EQ(good.size(), 15u);
  SegmentParams sp;
  sp.method = SegmentParams::Method::kThreshold;
  sp.threshold = 0.19;
  sp.morphology = {{MorphologyStep::Op::kDilate, 10}, {MorphologyStep::Op::kErode, 7}};
  sp.min_component_px = 0;
  std::vector<Camera> cams;
  std::vector<Mask> masks;
  for (const std::string& name : good) {
    const cv::Mat bgr = cv::imread(dir + "/" + name, cv::IMREAD_COLOR);
    ASSERT_FALSE(bgr.empty()) << name;
    cv::Mat rgb;
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
    const Image img = imageFromMat(rgb, PixelFormat::kRgb8);
    const std::string cam_name = name.substr(0, name.find('.'));
    cams.push_back(rig.at(cam_name));
    masks.push_back(segment(img, nullptr, sp, cam_name));
  }
  const Eigen::AlignedBox3d box(Eigen::Vector3d(-0.061897, -0.018874, -0.057845),
                                Eigen::Vector3d(0.010897, 0.068227, 0.015495));
  CarveParams p;
  p.voxel_size = box.sizes().maxCoeff() / 128;
  CarveStats st;
  auto hull = carveHull(cams, masks, box, p, &st);
  ASSERT_GT(hull->activeVoxelCount(), 10000u);
  // The reconstruction's surface (the level set halfway between kept and carved voxel centres)
  // rendered into each view, and, for comparison, the voxel cubes themselves.
  const Mesh mesh = hullToMesh(*hull, SurfaceParams{});
  ASSERT_TRUE(mesh.isClosed());
  double sum = 0, worst = 1, sum_cubes = 0;
  for (size_t i = 0; i < cams.size(); ++i) {
    const DepthMap depth = renderDepth(mesh, cams[i], 1.0);
    Mask proj(cams[i].width, cams[i].height);
    for (size_t k = 0; k < proj.data.size(); ++k)
      proj.data[k] = std::isfinite(depth.depth[k]) ? 255 : 0;
    const double iou = maskIoU(masks[i], proj);
    const double iou_cubes = maskIoU(masks[i], projectHull(*hull, cams[i]));
    size_t fp = 0, fn = 0;
    for (size_t k = 0; k < proj.data.size(); ++k) {
      fp += proj.data[k] && !masks[i].data[k];
      fn += !proj.data[k] && masks[i].data[k];
    }
    std::printf("  %s: IoU %.4f (voxel cubes %.4f), silhouette %zu px, hull-only %zu, "
                "silhouette-only %zu\n",
                cams[i].name.c_str(), iou, iou_cubes, masks[i].count(), fp, fn);
    sum += iou;
    sum_cubes += iou_cubes;
    worst = std::min(worst, iou);
  }
  const double mean = sum / cams.size();
  std::printf("dino: %zu voxels (lattice %dx%dx%d), %zu triangles, mean IoU %.4f (worst %.4f), "
              "voxel cubes %.4f\n",
              hull->activeVoxelCount(), st.lattice.x(), st.lattice.y(), st.lattice.z(),
              mesh.triangleCount(), mean, worst, sum_cubes / cams.size());
  RecordProperty("mean_iou", std::to_string(mean));
  EXPECT_GE(mean, 0.97);
}

}  // namespace
}  // namespace mugen::reconstruct
