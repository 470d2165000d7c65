// Silhouette-cue fusion (segment_fusion.h): a camera that reads part of the performer as the
// floor in shadow must not carve that part away when the other cameras clearly see it, and
// shadows on the floor, which every camera reads so, stay out.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "capture/studio/sim_record.h"
#include "core/error.h"
#include "core/fileio.h"
#include "core/take.h"
#include "preprocess/reconstruct/carve.h"
#include "preprocess/reconstruct/pipeline.h"
#include "preprocess/reconstruct/segment_fusion.h"
#include "tests/support/images.h"
#include "tests/support/test_support.h"

namespace mugen::reconstruct {
namespace {

using test::solidImage;

TEST(SegmentFusion, ShadowLikePixelsAreAmbiguousThePlateAndClearColoursAreNot) {
  const SegmentParams p;
  const Image plate = solidImage(8, 8, 160, 106, 62);  // a floor plank
  EXPECT_EQ(ambiguousPixels(solidImage(8, 8, 96, 64, 37), plate, p, 0.9).count(), 64u)
      << "the plank at 0.6 of its brightness: shadow, or dark skin of its hue";
  EXPECT_EQ(ambiguousPixels(plate, plate, p, 0.9).count(), 0u) << "the plate itself";
  EXPECT_EQ(ambiguousPixels(solidImage(8, 8, 40, 90, 170), plate, p, 0.9).count(), 0u)
      << "a blue shirt is clear foreground";
  EXPECT_EQ(ambiguousPixels(solidImage(8, 8, 152, 101, 59), plate, p, 0.9).count(), 0u)
      << "0.95 of the plate: lighting, not a body";
}

TEST(SegmentFusion, ConfigReadsAndWritesItsKeys) {
  const ReconstructConfig c = ReconstructConfig::fromJson(
      nlohmann::json::parse(R"({"fusion": {"enabled": true, "ambiguous_alpha": 0.8,
                                          "min_clear_fraction": 0.6, "min_height": 0.2}})"),
      "test.json");
  EXPECT_TRUE(c.fusion.enabled);
  EXPECT_DOUBLE_EQ(c.fusion.ambiguous_alpha, 0.8);
  EXPECT_DOUBLE_EQ(c.fusion.min_clear_fraction, 0.6);
  EXPECT_DOUBLE_EQ(c.fusion.min_height, 0.2);
  EXPECT_EQ(ReconstructConfig::fromJson(c.toJson(), "round trip").toJson(), c.toJson());
  EXPECT_FALSE(ReconstructConfig{}.fusion.enabled) << "off by default";
  try {
    ReconstructConfig::fromJson(nlohmann::json::parse(R"({"fusion": {"min_clear_fraction": 2}})"),
                                "test.json");
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("test.json.fusion.min_clear_fraction"), std::string::npos)
        << e.what();
  }
}

// Distance from p to the segment ab.
double toSegment(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (a + t * ab - p).norm();
}

struct Hull {
  size_t voxels = 0, forearm = 0, floor = 0;  // all, within 4 cm of the forearm, below 10 cm
};

Hull hullOf(const FrameOutput& out, const Eigen::Vector3d& elbow, const Eigen::Vector3d& wrist) {
  const HullGrid::Ptr g = hullFromBytes(out.clip_frame.volume, "test");
  const double vs = g->voxelSize()[0];
  Hull h;
  for (auto it = g->cbeginValueOn(); it; ++it) {
    const Eigen::Vector3d p = Eigen::Vector3d(it.getCoord().x(), it.getCoord().y(), it.getCoord().z()) * vs;
    ++h.voxels;
    h.forearm += toSegment(p, elbow, wrist) < 0.04;
    h.floor += p.z() < 0.1;
  }
  return h;
}

Eigen::Vector3d joint(const nlohmann::json& gt, const std::string& name) {
  for (const auto& j : gt.at("joints"))
    if (j.at("name") == name) {
      const auto& p = j.at("position");
      return {p[0].get<double>(), p[1].get<double>(), p[2].get<double>()};
    }
  ADD_FAILURE() << "no joint " << name;
  return Eigen::Vector3d::Zero();
}

// The built-in actor waving, one frame through rig-studio8 at 1 cm. In the two upper cameras
// the right forearm's pixels are replaced by their plate at 0.6 of its brightness: what dark
// skin of the floor's hue looks like against the floor (docs/reconstruction.md, "Camouflage").
TEST(SegmentFusion, CamouflagedForearmSeenByTheOtherCamerasIsKept) {
  test::TempDir dir;
  studio::SimRecordOptions o;
  o.actor = "builtin";
  o.motion = "wave";
  o.start_s = 0.5;
  o.frames = 1;
  o.rig_path = test::sourceDir() + "/config/rig-studio8.json";
  o.out_dir = dir.str("take");
  o.progress = false;
  studio::recordSimTake(o);
  const TakeReader take(o.out_dir);
  const Rig& rig = take.rig();
  const nlohmann::json gt = readJsonFile(take.groundTruthJointsPath(0));
  const Eigen::Vector3d elbow = joint(gt, "r_elbow"), wrist = joint(gt, "r_wrist");

  FrameInput in;
  auto set = take.readSet(0);
  for (size_t c = 0; c < rig.cameras.size(); ++c) {
    in.images.push_back(*set[c]);
    in.plates.push_back(*take.background(c));
  }
  // The two highest cameras.
  std::vector<size_t> order(rig.cameras.size());
  for (size_t c = 0; c < order.size(); ++c) order[c] = c;
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return rig.cameras[a].center().z() > rig.cameras[b].center().z();
  });
  FrameInput camo = in;
  for (size_t k = 0; k < 2; ++k) {
    const size_t c = order[k];
    const Camera& cam = rig.cameras[c];
    const Mask truth = readMaskPng(take.dir() + "/ground_truth/masks/" + cam.name + "/frame_000000.png");
    Image& img = camo.images[c];
    const Image& plate = in.plates[c];
    size_t changed = 0;
    for (int y = 0; y < cam.height; ++y)
      for (int x = 0; x < cam.width; ++x) {
        if (!truth.at(x, y)) continue;
        // The pixel's ray passes within 5 cm of the forearm.
        const Eigen::Vector3d ray = cam.unprojectRay(Eigen::Vector2d(x, y));
        const Eigen::Vector3d mid = 0.5 * (elbow + wrist);
        const Eigen::Vector3d onray = cam.center() + ray * ray.dot(mid - cam.center());
        if (toSegment(onray, elbow, wrist) > 0.05) continue;
        const size_t i = (static_cast<size_t>(y) * cam.width + x) * 3;
        for (int ch = 0; ch < 3; ++ch)
          img.data[i + ch] = static_cast<uint8_t>(std::lround(0.6 * plate.data[i + ch]));
        ++changed;
      }
    ASSERT_GT(changed, 500u) << cam.name << " sees the forearm";
  }

  ReconstructConfig hard;
  hard.carve.voxel_size = 0.01;
  ReconstructConfig fused = hard;
  fused.fusion.enabled = true;
  const Eigen::AlignedBox3d volume = captureVolume(rig, hard);
  const FrameOutput clean_out = reconstructFrame(rig, in, hard, volume);
  const FrameOutput clean_fused_out = reconstructFrame(rig, in, fused, volume);
  const FrameOutput cut_out = reconstructFrame(rig, camo, hard, volume);
  const FrameOutput kept_out = reconstructFrame(rig, camo, fused, volume);
  const Hull clean = hullOf(clean_out, elbow, wrist), clean_fused = hullOf(clean_fused_out, elbow, wrist);
  const Hull cut = hullOf(cut_out, elbow, wrist), kept = hullOf(kept_out, elbow, wrist);
  std::printf("forearm voxels: clean %zu (fused %zu), camouflaged %zu, camouflaged and fused %zu; "
              "below 10 cm %zu, %zu, %zu, %zu; hull voxels %zu, %zu, %zu, %zu\n",
              clean.forearm, clean_fused.forearm, cut.forearm, kept.forearm, clean.floor,
              clean_fused.floor, cut.floor, kept.floor, clean.voxels, clean_fused.voxels,
              cut.voxels, kept.voxels);
  ASSERT_GT(clean.forearm, 100u);
  EXPECT_LT(cut.forearm, clean.forearm / 2) << "the hard-mask hull loses the forearm";
  EXPECT_GT(kept.forearm, clean.forearm * 9 / 10) << "fusion keeps it";
  // The shadow on the floor stays out, with or without the camouflage.
  EXPECT_LE(clean_fused.floor, clean.floor * 105 / 100);
  EXPECT_LE(kept.floor, clean.floor * 105 / 100);
  // Against the true silhouettes: the camouflaged cameras get the forearm back, and no camera's
  // silhouette is worse than the hard one's on the clean frame.
  for (size_t c = 0; c < rig.cameras.size(); ++c) {
    const Camera& cam = rig.cameras[c];
    const Mask truth = readMaskPng(take.dir() + "/ground_truth/masks/" + cam.name + "/frame_000000.png");
    const double iou_clean = maskIoU(clean_out.silhouettes[c], truth);
    const double iou_clean_fused = maskIoU(clean_fused_out.silhouettes[c], truth);
    const double iou_cut = maskIoU(cut_out.silhouettes[c], truth);
    const double iou_kept = maskIoU(kept_out.silhouettes[c], truth);
    std::printf("%s IoU: clean %.4f (fused %.4f), camouflaged %.4f (fused %.4f)\n", cam.name.c_str(),
                iou_clean, iou_clean_fused, iou_cut, iou_kept);
    EXPECT_GE(iou_clean_fused, iou_clean - 0.005) << cam.name;
    if (c == order[0] || c == order[1]) {
      EXPECT_GT(iou_kept, iou_cut + 0.02) << cam.name;
    }
  }
}

}  // namespace
}  // namespace mugen::reconstruct
