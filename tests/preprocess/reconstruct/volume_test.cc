// The capture volume derived when neither rig nor config names one: from the space the cameras
// see, tightened by the take's silhouettes; the config's box still wins.
#include "preprocess/reconstruct/volume.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/take.h"
#include "preprocess/reconstruct/pipeline.h"
#include "tests/preprocess/reconstruct/synthetic_take.h"
#include "tests/support/test_support.h"

namespace mugen::reconstruct {
namespace {

using test::Sphere;

std::vector<Camera> studioRing() {
  // Eight cameras 4 m from the centre at 2 m, looking at the middle of a standing person.
  return test::ringCameras(8, 4.0, 2.0, Eigen::Vector3d(0, 0, 1.0), 320, 240, 260);
}

Eigen::AlignedBox3d bounds(const std::vector<Sphere>& balls) {
  Eigen::AlignedBox3d b;
  for (const Sphere& s : balls) {
    b.extend(s.centre - Eigen::Vector3d::Constant(s.radius));
    b.extend(s.centre + Eigen::Vector3d::Constant(s.radius));
  }
  return b;
}

TEST(CaptureVolume, TheSeenSpaceLiesBetweenTheFloorAndAPersonsReach) {
  const auto cams = studioRing();
  const auto box = viewedVolume(cams, 2);
  ASSERT_TRUE(box.has_value());
  EXPECT_GE(box->min().z(), 0.0);
  EXPECT_LE(box->max().z(), 2.5);
  EXPECT_TRUE(box->contains(Eigen::Vector3d(0, 0, 0.05)));
  EXPECT_TRUE(box->contains(Eigen::Vector3d(0, 0, 2.4)));
  // Seen by all eight: a smaller space, still around the centre.
  const auto all = viewedVolume(cams, 8);
  ASSERT_TRUE(all.has_value());
  EXPECT_TRUE(box->contains(*all));
  EXPECT_TRUE(all->contains(Eigen::Vector3d(0, 0, 1.0)));
  EXPECT_FALSE(viewedVolume(cams, 9).has_value());
}

TEST(CaptureVolume, TightenedByTheSilhouettesItHoldsTheBodyAndLittleElse) {
  const auto cams = studioRing();
  std::vector<std::vector<Sphere>> frames;
  for (int f = 0; f < 3; ++f) {
    auto person = test::syntheticPerson();
    for (Sphere& s : person) s.centre.x() += 0.3 * f;  // walking along x
    frames.push_back(person);
  }
  CarveParams carve;
  const DerivedVolume d = deriveCaptureVolume(cams, carve, 3, [&](uint32_t f) {
    std::vector<Mask> m;
    for (const Camera& c : cams) m.push_back(test::ballsSilhouette(c, frames[f]));
    return m;
  });
  EXPECT_EQ(d.frames_sampled, (std::vector<uint32_t>{0, 1, 2}));
  Eigen::AlignedBox3d truth;
  for (const auto& fr : frames) truth.extend(bounds(fr));
  truth.min().z() = std::max(truth.min().z(), 0.0);  // the soles' balls dip 5 mm into the floor
  EXPECT_TRUE(d.box.contains(truth)) << d.toJson().dump();
  EXPECT_LE(d.box.volume(), 3.0 * truth.volume()) << d.toJson().dump();
  EXPECT_GE(d.box.min().z(), 0.0);
}

// Four cameras far out (a small studio: 5.8 m, 640x480, about 1.2 cm a pixel): the cones of two
// facing cameras meet along the whole line between them, where the others do not look, and
// the raised arm is thinner than the coarse carve's voxels. The box still holds the body, arm
// included, and not those phantoms.
TEST(CaptureVolume, FourDistantCamerasLeaveOutPhantomsAndKeepTheRaisedArm) {
  std::vector<Camera> cams;
  const double az[] = {40, 128, 222, 313}, height[] = {1.6, 2.1, 1.8, 1.95};
  for (int i = 0; i < 4; ++i) {
    const double a = az[i] * M_PI / 180;
    cams.push_back(test::lookAtCamera("cam" + std::to_string(i),
                                      Eigen::Vector3d(5.8 * std::cos(a), 5.8 * std::sin(a), height[i]),
                                      Eigen::Vector3d(0, 0, 1.0), 640, 480, 490));
  }
  auto person = test::syntheticPerson();
  for (int k = 0; k < 8; ++k) person.push_back({Eigen::Vector3d(0.2, 0.0, 1.55 + 0.06 * k), 0.03});
  CarveParams carve;
  const DerivedVolume d = deriveCaptureVolume(cams, carve, 1, [&](uint32_t) {
    std::vector<Mask> m;
    for (const Camera& c : cams) m.push_back(test::ballsSilhouette(c, person));
    return m;
  });
  Eigen::AlignedBox3d truth = bounds(person);
  truth.min().z() = std::max(truth.min().z(), 0.0);
  EXPECT_TRUE(d.box.contains(truth)) << d.toJson().dump();
  // The phantoms lie metres out along the lines between facing cameras; four views' hull of the
  // body itself and the 10 cm margin stay within half a metre of it.
  for (int a = 0; a < 2; ++a) {
    EXPECT_LT(truth.min()[a] - d.box.min()[a], 0.5) << d.toJson().dump();
    EXPECT_LT(d.box.max()[a] - truth.max()[a], 0.5) << d.toJson().dump();
  }
}

TEST(CaptureVolume, NothingSeenOrNothingCarvedIsAnErrorThatNamesTheOverride) {
  const auto cams = studioRing();
  CarveParams carve;
  carve.min_views = 9;
  auto none = [&](uint32_t) { return std::vector<Mask>(cams.size(), Mask(320, 240)); };
  try {
    deriveCaptureVolume(cams, carve, 2, none);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("carve.capture_volume"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("min_views"), std::string::npos) << e.what();
  }
  carve.min_views = 2;
  try {
    deriveCaptureVolume(cams, carve, 2, none);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("carve.capture_volume"), std::string::npos) << e.what();
  }
}

// A take of a ball on black with no capture volume in its rig, segmented by brightness.
void writeBallTake(const std::string& dir) {
  Rig rig;
  rig.name = "ball";
  rig.cameras = studioRing();
  TakeWriter w(dir, rig, test::importTakeInfo(rig));
  for (uint32_t f = 0; f < 2; ++f) {
    std::vector<std::optional<Image>> set;
    for (const Camera& c : rig.cameras) {
      set.push_back(test::silhouetteImage(test::sphereSilhouette(c, {{{0.1 * f, 0.2, 1.0}, 0.25}}), 200));
    }
    w.writeSet(f, f / 10.0, set);
  }
  w.finish();
}

TEST(CaptureVolume, ReconstructDerivesReportsAndStillTakesTheConfigsBox) {
  test::TempDir dir;
  writeBallTake(dir.str("take"));
  ReconstructOptions o;
  o.take_dir = dir.str("take");
  o.out_path = dir.str("out.clip");
  o.progress = false;
  ReconstructConfig c;
  c.segment.method = SegmentParams::Method::kThreshold;
  c.carve.voxel_size = 0.02;
  nlohmann::json r = reconstructTake(o, c);
  EXPECT_EQ(r["capture_volume_source"], "derived");
  ASSERT_TRUE(r.contains("capture_volume_derived"));
  EXPECT_EQ(r["capture_volume_derived"]["frames_sampled"].size(), 2u);
  const auto& lo = r["capture_volume"]["min"];
  const auto& hi = r["capture_volume"]["max"];
  // The two balls span x in [-0.25, 0.35], y in [-0.05, 0.45], z in [0.75, 1.25].
  EXPECT_LE(lo[0].get<double>(), -0.25);
  EXPECT_GE(hi[0].get<double>(), 0.35);
  EXPECT_LE(lo[2].get<double>(), 0.75);
  EXPECT_GE(hi[2].get<double>(), 1.25);
  EXPECT_LT(hi[0].get<double>() - lo[0].get<double>(), 1.2);

  c.carve.capture_volume =
      Eigen::AlignedBox3d(Eigen::Vector3d(-0.5, -0.4, 0.6), Eigen::Vector3d(0.6, 0.7, 1.4));
  o.out_path = dir.str("out2.clip");
  r = reconstructTake(o, c);
  EXPECT_EQ(r["capture_volume_source"], "config");
  EXPECT_FALSE(r.contains("capture_volume_derived"));
  EXPECT_DOUBLE_EQ(r["capture_volume"]["min"][1].get<double>(), -0.4);
  EXPECT_FALSE(r.contains("warnings")) << "2 cm voxels are coarser than the 1.5 cm pixels";

  // 4 m away at f = 260 px a pixel covers 1.5 cm: 1 cm voxels are finer than the footage.
  c.carve.voxel_size = 0.01;
  o.out_path = dir.str("out3.clip");
  r = reconstructTake(o, c);
  EXPECT_NEAR(r["pixel_footprint_m"].get<double>(), 4.0 / 260, 0.002);
  ASSERT_TRUE(r.contains("warnings"));
  EXPECT_NE(r["warnings"][0].get<std::string>().find("pixel footprint"), std::string::npos);
}

}  // namespace
}  // namespace mugen::reconstruct
