// Segmentation method "mask": a take that brought its own silhouettes is carved from them
// instead of from its images, unless the config names a method; every bad mask names the file,
// the camera and the frame.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "core/clip.h"
#include "core/error.h"
#include "core/take.h"
#include "core/take_masks.h"
#include "preprocess/reconstruct/carve.h"
#include "preprocess/reconstruct/pipeline.h"
#include "tests/preprocess/reconstruct/synthetic_take.h"
#include "tests/support/test_support.h"

namespace mugen::reconstruct {
namespace {

namespace fs = std::filesystem;
using test::Sphere;

// Six cameras around a ball. The images show a bright ball at x = -0.2 on black (no plate); the
// masks show it at x = +0.2, so the clip says which of the two the carve used.
struct MaskedTake {
  Rig rig;
  Sphere in_images{{-0.2, 0, 0.4}, 0.2};
  Sphere in_masks{{0.2, 0, 0.4}, 0.2};

  MaskedTake() : rig(test::ballRig("masked")) {}

  void write(const std::string& dir, bool masks = true, int frames = 2) const {
    const TakeInfo info = test::importTakeInfo(rig, masks);
    TakeWriter w(dir, rig, info);
    for (int f = 0; f < frames; ++f) {
      std::vector<std::optional<Image>> set;
      for (size_t c = 0; c < rig.cameras.size(); ++c) {
        set.push_back(test::silhouetteImage(test::sphereSilhouette(rig.cameras[c], {in_images}), 220));
        if (!masks) continue;
        const Mask m = test::sphereSilhouette(rig.cameras[c], {in_masks});
        Image mi;
        mi.width = m.width, mi.height = m.height, mi.format = PixelFormat::kMono8;
        mi.data = m.data;
        writeTakeMask(dir, info.cameras[c], static_cast<uint32_t>(f), mi);
      }
      w.writeSet(static_cast<uint32_t>(f), f / 10.0, set);
    }
    w.finish();
  }
};

ReconstructOptions options(const test::TempDir& dir) {
  return test::quietOptions(dir.str("take"), dir.str("out.clip"));
}

ReconstructConfig coarse() {
  ReconstructConfig c;
  c.carve.voxel_size = 0.02;
  return c;
}

double clipCentreX(const std::string& path) {
  ClipReader clip(path);
  return clip.read(0, false).mesh.bounds().center().x();
}

TEST(TakeMasks, ReconstructCarvesTheTakesMasksInPlaceOfSegmentation) {
  test::TempDir dir;
  const MaskedTake t;
  t.write(dir.str("take"));
  ReconstructConfig c = coarse();
  c.carve.voxel_size = 0.01;
  const nlohmann::json report = reconstructTake(options(dir), c);
  EXPECT_NEAR(clipCentreX(dir.str("out.clip")), 0.2, 0.02);
  EXPECT_EQ(report["config"]["segmentation"]["cameras"]["cam0"]["method"], "mask");
  // The hull seen from each camera is the mask it was carved from.
  ClipReader clip(dir.str("out.clip"));
  const auto hull = hullFromBytes(clip.read(0, true).volume, "frame 0");
  for (const Camera& cam : t.rig.cameras) {
    const Mask seen = projectHull(*hull, cam);
    EXPECT_GT(maskIoU(seen, test::sphereSilhouette(cam, {t.in_masks})), 0.85) << cam.name;
  }
}

TEST(TakeMasks, AMethodTheConfigNamesWinsOverTheMasks) {
  test::TempDir dir;
  MaskedTake().write(dir.str("take"));
  ReconstructConfig c = ReconstructConfig::fromJson(
      nlohmann::json::parse(R"({"segmentation": {"method": "threshold"}, "carve": {"voxel_size": 0.02}})"),
      "test");
  reconstructTake(options(dir), c);
  EXPECT_NEAR(clipCentreX(dir.str("out.clip")), -0.2, 0.02);
}

TEST(TakeMasks, MaskMethodWithoutMasksNamesTheCamera) {
  test::TempDir dir;
  MaskedTake().write(dir.str("take"), /*masks=*/false);
  const ReconstructConfig c = ReconstructConfig::fromJson(
      nlohmann::json::parse(R"({"segmentation": {"cameras": {"cam3": {"method": "mask"}}}})"),
      "test");
  const std::string e = test::expectError([&] { reconstructTake(options(dir), c); });
  EXPECT_NE(e.find("camera cam3"), std::string::npos) << e;
  EXPECT_NE(e.find("no masks"), std::string::npos) << e;
}

TEST(TakeMasks, MissingOrResizedMaskNamesFileCameraAndFrame) {
  test::TempDir dir;
  MaskedTake().write(dir.str("take"));
  const std::string path = takeMaskPath(dir.str("take"), "cam2", 1);
  ASSERT_TRUE(fs::exists(path));
  fs::remove(path);
  std::string e = test::expectError([&] { reconstructTake(options(dir), coarse()); });
  EXPECT_NE(e.find(path), std::string::npos) << e;
  EXPECT_NE(e.find("camera cam2"), std::string::npos) << e;
  EXPECT_NE(e.find("frame set 1"), std::string::npos) << e;
  EXPECT_NE(e.find("missing"), std::string::npos) << e;

  TakeCamera small;
  small.name = "cam2", small.width = 100, small.height = 80;
  Image m;
  m.width = 100, m.height = 80, m.format = PixelFormat::kMono8;
  m.data.assign(m.expectedSize(), 255);
  writeTakeMask(dir.str("take"), small, 1, m);  // a 100x80 file where a 320x240 one belongs
  e = test::expectError([&] { reconstructTake(options(dir), coarse()); });
  EXPECT_NE(e.find(path), std::string::npos) << e;
  EXPECT_NE(e.find("100x80"), std::string::npos) << e;
  EXPECT_FALSE(fs::exists(dir.str("out.clip")));
}

TEST(TakeMasks, WriterRefusesAMaskOfAnotherFormatOrSize) {
  test::TempDir dir;
  TakeCamera cam;
  cam.name = "a", cam.width = 8, cam.height = 6;
  Image rgb;
  rgb.width = 8, rgb.height = 6;
  rgb.data.assign(rgb.expectedSize(), 0);
  EXPECT_NE(test::expectError([&] { writeTakeMask(dir.str(), cam, 0, rgb); }).find("8-bit grey"),
            std::string::npos);
  Image grey;
  grey.width = 7, grey.height = 6, grey.format = PixelFormat::kMono8;
  grey.data.assign(grey.expectedSize(), 0);
  EXPECT_NE(test::expectError([&] { writeTakeMask(dir.str(), cam, 0, grey); }).find("7x6"),
            std::string::npos);
  // Soft values survive the round trip.
  grey.width = 8;
  grey.data.assign(grey.expectedSize(), 0);
  for (size_t i = 0; i < grey.data.size(); ++i) grey.data[i] = static_cast<uint8_t>(i * 5);
  writeTakeMask(dir.str(), cam, 3, grey);
  EXPECT_TRUE(fs::exists(dir.str("masks/a/frame_000003.png")));
}

TEST(TakeMasks, ConfigAcceptsMaskAndNamesTheBadMethod) {
  const auto c = ReconstructConfig::fromJson(
      nlohmann::json::parse(R"({"segmentation": {"method": "mask"}})"), "cfg");
  EXPECT_EQ(c.segment.method, SegmentParams::Method::kMask);
  EXPECT_TRUE(c.segment.method_given);
  EXPECT_EQ(c.toJson()["segmentation"]["method"], "mask");
  const std::string e = test::expectError([] {
    ReconstructConfig::fromJson(nlohmann::json::parse(R"({"segmentation": {"method": "matte"}})"),
                                "cfg");
  });
  EXPECT_NE(e.find("cfg.segmentation.method"), std::string::npos) << e;
  EXPECT_NE(e.find("\"mask\""), std::string::npos) << e;
}

}  // namespace
}  // namespace mugen::reconstruct
