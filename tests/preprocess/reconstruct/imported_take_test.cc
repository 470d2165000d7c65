// Footage that left mugen and came back through `import` reconstructs to
// the same visual hull. A virtual-studio take is exported the way other systems hand footage
// over - one lossy H.264 video per camera (yuv420p, so colour is subsampled and quantised) and
// one OpenCV FileStorage calibration per camera in millimetres with world z pointing down -
// imported, and both takes are carved on the same lattice.
#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "capture/import/import.h"
#include "capture/studio/sim_record.h"
#include "core/clip.h"
#include "core/rig.h"
#include "core/take.h"
#include "preprocess/reconstruct/carve.h"
#include "preprocess/reconstruct/pipeline.h"
#include "tests/support/test_support.h"

namespace mugen {
namespace {

namespace fs = std::filesystem;

void writePng(const Image& rgb_image, const std::string& path) {
  const Image img = rgb_image.format == PixelFormat::kRgb8 ? rgb_image : toRgb8(rgb_image);
  cv::Mat rgb(img.height, img.width, CV_8UC3, const_cast<uint8_t*>(img.data.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  ASSERT_TRUE(cv::imwrite(path, bgr)) << path;
}

// Voxel IoU of two hulls on the same lattice (the voxel size and capture volume are equal).
double voxelIoU(const reconstruct::HullGrid& a, const reconstruct::HullGrid& b) {
  auto bacc = b.getConstAccessor();
  size_t both = 0;
  for (auto it = a.cbeginValueOn(); it; ++it) both += bacc.isValueOn(it.getCoord());
  const size_t uni = a.activeVoxelCount() + b.activeVoxelCount() - both;
  return uni == 0 ? 1.0 : static_cast<double>(both) / static_cast<double>(uni);
}

TEST(ImportIntegration, ImportedTakeReconstructsToTheSameHull) {
  test::TempDir dir;
  constexpr uint32_t kFrames = 2;
  studio::SimRecordOptions rec;
  rec.motion = "wave";
  rec.frames = kFrames;
  rec.fps = 5;  // frames 0.2 s apart: two clearly different poses, so a frame shift would show
  rec.rig_path = test::sourceDir() + "/config/rig-studio4.json";
  rec.out_dir = dir.str("original");
  rec.masks = false;
  rec.progress = false;
  studio::recordSimTake(rec);

  const TakeReader orig(rec.out_dir);
  const Rig file_rig = transformRig(orig.rig(), zUpFromUp(-Eigen::Vector3d::UnitZ()).inverse());
  importer::ImportOptions imp;
  for (size_t c = 0; c < orig.cameraCount(); ++c) {
    const std::string name = orig.info().cameras[c].name;
    const fs::path png = dir.path() / ("png_" + name);
    fs::create_directories(png);
    for (uint32_t f = 0; f < kFrames; ++f) {
      char file[32];
      std::snprintf(file, sizeof file, "%06u.png", f);
      writePng(*orig.readImage(f, c), (png / file).string());
    }
    writePng(*orig.background(c), dir.str(name + "_bg.png"));
    const std::string video = dir.str(name + ".mp4");
    const std::string cmd = "ffmpeg -loglevel error -y -framerate 5 -i " + png.string() +
                            "/%06d.png -c:v libx264 -preset ultrafast -crf 18 -pix_fmt yuv420p " +
                            video + " 2>&1";
    std::string out;
    ASSERT_EQ(test::runCommand(cmd, &out), 0) << cmd << "\n" << out;
    exportOpenCvCamera(file_rig.cameras[c], dir.str(name + ".yml"), 0.001);
    imp.cameras.push_back({name, video, dir.str(name + "_bg.png"), dir.str(name + ".yml"), "", ""});
  }
  imp.metres_per_unit = 0.001;
  imp.world_up = "-z";
  imp.out_dir = dir.str("imported");
  imp.progress = false;
  importer::importFootage(imp);

  // Calibration files carry no capture volume: a studio names it in the reconstruction config.
  reconstruct::ReconstructConfig config;
  config.carve.capture_volume = orig.rig().capture_volume;
  std::vector<ClipReader> clips;
  for (const char* name : {"original", "imported"}) {
    reconstruct::ReconstructOptions o;
    o.take_dir = dir.str(name);
    o.out_path = dir.str(std::string(name) + ".clip");
    o.voxel_size = 0.01;  // the lattice, not the fineness, is what must agree
    o.progress = false;
    reconstruct::reconstructTake(o, config);
    clips.emplace_back(o.out_path);
  }
  ASSERT_EQ(clips[0].frameCount(), kFrames);
  ASSERT_EQ(clips[1].frameCount(), kFrames);
  double worst = 1;
  for (uint32_t f = 0; f < kFrames; ++f) {
    const auto a = reconstruct::hullFromBytes(clips[0].read(f, true).volume, "original");
    const auto b = reconstruct::hullFromBytes(clips[1].read(f, true).volume, "imported");
    ASSERT_GT(a->activeVoxelCount(), 1000u) << "frame " << f << ": the original hull is empty";
    const double iou = voxelIoU(*a, *b);
    std::printf("frame %u: %zu and %zu voxels, IoU %.4f\n", f,
                static_cast<size_t>(a->activeVoxelCount()),
                static_cast<size_t>(b->activeVoxelCount()), iou);
    worst = std::min(worst, iou);
  }
  RecordProperty("hull_iou_min", std::to_string(worst));
  EXPECT_GE(worst, 0.95);
  // The imported frames are the original ones, not their neighbours: frame 0 of one against
  // frame 1 of the other agrees less than each frame with itself.
  const auto a0 = reconstruct::hullFromBytes(clips[0].read(0, true).volume, "original");
  const auto b1 = reconstruct::hullFromBytes(clips[1].read(1, true).volume, "imported");
  const double shifted = voxelIoU(*a0, *b1);
  std::printf("frame 0 against frame 1: IoU %.4f\n", shifted);
  EXPECT_LT(shifted, worst);
}

}  // namespace
}  // namespace mugen
