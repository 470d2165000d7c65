// The calibrated-rig bar: a take carved with the rig that calibration recovered (from the
// virtual studio's calibration recordings) gives the same visual hull as with the true rig.
// Silhouettes are the studio's ground-truth masks, so that only the rig differs.
#include <gtest/gtest.h>

#include <filesystem>

#include "capture/calibrate/extrinsics.h"
#include "capture/calibrate/intrinsics.h"
#include "capture/studio/calib_record.h"
#include "capture/studio/sim_record.h"
#include "core/rig.h"
#include "preprocess/reconstruct/carve.h"
#include "tests/support/test_support.h"

namespace mugen {
namespace {

namespace fs = std::filesystem;

double voxelIoU(const reconstruct::HullGrid& a, const reconstruct::HullGrid& b, size_t* na,
                size_t* nb) {
  size_t inter = 0;
  *na = a.activeVoxelCount();
  *nb = b.activeVoxelCount();
  auto acc = b.getConstAccessor();
  for (auto it = a.cbeginValueOn(); it; ++it) {
    if (it.isVoxelValue()) {
      inter += acc.isValueOn(it.getCoord()) ? 1 : 0;
    } else {
      openvdb::CoordBBox box;
      it.getBoundingBox(box);
      for (auto c = box.begin(); c; ++c) inter += acc.isValueOn(*c) ? 1 : 0;
    }
  }
  const size_t uni = *na + *nb - inter;
  return uni ? static_cast<double>(inter) / uni : 1.0;
}

TEST(CalibrationHullIntegration, RecoveredRigCarvesTheTrueHull) {
  test::TempDir dir;
  const std::string rig_path = test::sourceDir() + "/config/rig-studio8.json";
  const Rig truth = Rig::load(rig_path);
  const calib::BoardSpec board = calib::parseBoardSpec("checker:9x6:0.1");

  studio::CalibrationRecordOptions rec;
  rec.rig_path = rig_path;
  rec.board = board;
  rec.take_dir = dir.str("calib_take");
  rec.poses = 14;
  rec.intrinsics_dir = dir.str("intr");
  rec.views = 6;
  rec.seed = 9;
  rec.progress = false;
  studio::recordCalibration(rec);

  std::vector<Camera> intrinsics;
  for (const Camera& cam : truth.cameras) {
    calib::IntrinsicsOptions o;
    o.camera_name = cam.name;
    o.progress = false;
    intrinsics.push_back(
        calib::calibrateIntrinsicsFromImages(dir.str("intr/" + cam.name), board, o).camera);
    intrinsics.back().serial = cam.serial;
  }
  calib::ExtrinsicsOptions eo;
  eo.progress = false;
  const calib::ExtrinsicsResult cal =
      calib::calibrateExtrinsics(rec.take_dir, board, intrinsics, eo);
  std::printf("calibration: RMS %.3f px over %u frame sets\n", cal.rms_px, cal.frames_used);

  studio::SimRecordOptions sim;
  sim.motion = "wave";
  sim.frames = 3;
  sim.fps = 4;
  sim.rig_path = rig_path;
  sim.out_dir = dir.str("take");
  sim.progress = false;
  studio::recordSimTake(sim);

  reconstruct::CarveParams cp;
  cp.voxel_size = 0.01;
  const Eigen::AlignedBox3d volume = *truth.capture_volume;
  double worst = 1;
  for (uint32_t f = 0; f < sim.frames; ++f) {
    std::vector<reconstruct::Mask> masks;
    for (const Camera& cam : truth.cameras)
      masks.push_back(reconstruct::readMaskPng(studio::groundTruthMaskPath(sim.out_dir, cam.name, f)));
    const auto with_truth = reconstruct::carveHull(truth.cameras, masks, volume, cp);
    const auto with_cal = reconstruct::carveHull(cal.rig.cameras, masks, volume, cp);
    size_t na = 0, nb = 0;
    const double iou = voxelIoU(*with_truth, *with_cal, &na, &nb);
    std::printf("frame %u: hull IoU %.4f (true rig %zu voxels, calibrated rig %zu)\n", f, iou, na, nb);
    ASSERT_GT(na, 10000u);
    worst = std::min(worst, iou);
  }
  RecordProperty("worst_hull_iou", std::to_string(worst));
  EXPECT_GE(worst, 0.97);
}

}  // namespace
}  // namespace mugen
