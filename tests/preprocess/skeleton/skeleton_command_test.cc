#include "preprocess/skeleton/skeleton_command.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "core/clip.h"
#include "core/error.h"
#include "core/fileio.h"
#include "preprocess/skeleton/picture.h"
#include "preprocess/skeleton/volume_vdb.h"
#include "tests/preprocess/skeleton/shapes.h"
#include "tests/support/test_support.h"

namespace mugen::skeleton {
namespace {

// A clip of three frames of the capsule mannequin at 2 cm voxels, volumes stored, skeletons
// left empty (so that --recompute visibly fills them).
std::string writeMannequinClip(const ::mugen::test::TempDir& dir, bool with_volume) {
  const std::string path = dir.str("m.clip");
  ClipWriter w(path, "mannequin", 30);
  const VoxelVolume v = test::mannequin(0.02);
  for (int i = 0; i < 3; ++i) {
    ClipFrame f;
    f.mesh.positions = {{0, 0, 0}, {0.5f, 0, 0}, {0, 0, 1.8f}};
    f.mesh.triangles = {{0, 1, 2}};
    if (with_volume) f.volume = vdbStreamFromVolume(v);
    f.timestamp = i / 30.0;
    f.source_frame = uint32_t(i);
    f.skeleton.valid = false;
    w.append(f);
  }
  w.finish();
  return path;
}

TEST(SkeletonCommand, RecomputesAndWritesJsonAndPictures) {
  ::mugen::test::TempDir dir;
  ExportSkeletonOptions o;
  o.clip = writeMannequinClip(dir, true);
  o.out = dir.str("out");
  o.pictures = true;
  o.recompute = true;
  o.last = 1;
  o.report = dir.str("report.json");
  const auto report = exportSkeletons(o);
  ASSERT_EQ(report.at("frames").size(), 2u);
  for (int i = 0; i < 2; ++i) {
    const auto j = readJsonFile(dir.str("out/frame_00000" + std::to_string(i) + ".skeleton.json"));
    EXPECT_EQ(j.at("endpoints"), 5);
    EXPECT_EQ(j.at("components"), 1);
    EXPECT_EQ(j.at("fused"), false);  // the mannequin's five ends
    EXPECT_EQ(report.at("frames")[i].at("fused"), false);
    const Skeleton s = skeletonFromJson(j.at("skeleton"), "exported");
    EXPECT_EQ(int(s.parts.size()), j.at("parts").get<int>());
    const cv::Mat png = cv::imread(dir.str("out/frame_00000" + std::to_string(i) + ".png"));
    ASSERT_FALSE(png.empty());
    EXPECT_EQ(png.rows, 600);
    EXPECT_EQ(png.cols, 900);
  }
  EXPECT_FALSE(std::filesystem::exists(dir.str("out/frame_000002.skeleton.json")));
  EXPECT_TRUE(std::filesystem::exists(dir.str("out/skeletons.json")));
  EXPECT_EQ(readJsonFile(o.report).at("frames").size(), 2u);
}

TEST(SkeletonCommand, RecomputeWithoutVolumesNamesTheFrame) {
  ::mugen::test::TempDir dir;
  ExportSkeletonOptions o;
  o.clip = writeMannequinClip(dir, false);
  o.out = dir.str("out");
  o.recompute = true;
  try {
    exportSkeletons(o);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(e.where().find("frame 0"), std::string::npos) << e.what();
    EXPECT_NE(e.why().find("volume"), std::string::npos) << e.what();
  }
}

TEST(SkeletonPicture, DrawsPartsAndNodesInBothViews) {
  Skeleton s;
  s.nodes = {{{0, 0, 0.2f}, SkeletonNode::Kind::kEndpoint}, {{0, 0, 1.6f}, SkeletonNode::Kind::kEndpoint}};
  SkeletonPart p;
  p.points = {{0, 0, 0.2f}, {0, 0, 1.6f}};
  p.start_node = 0;
  p.end_node = 1;
  s.parts.push_back(p);
  const auto bytes = skeletonPicturePng(Mesh{}, s, {});
  const cv::Mat img = cv::imdecode(bytes, cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());
  // The vertical line sits in the middle of each view; its colour is not the background grey.
  for (int view = 0; view < 2; ++view) {
    const cv::Vec3b c = img.at<cv::Vec3b>(300, 225 + view * 450);
    EXPECT_NE(c, cv::Vec3b(40, 40, 40)) << "view " << view;
  }
}

}  // namespace
}  // namespace mugen::skeleton
