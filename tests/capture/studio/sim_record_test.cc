// The virtual studio's command-line contract: the shipped rigs, and clear errors for a bad
// actor file, an unknown motion and a rig whose cameras do not see the capture volume.
#include <gtest/gtest.h>

#include <cmath>

#include "capture/studio/actor.h"
#include "capture/studio/lens.h"
#include "capture/studio/rig_builder.h"
#include "capture/studio/sim_record.h"
#include "core/error.h"
#include "core/fileio.h"
#include "core/rig.h"
#include "tests/support/test_support.h"

namespace mugen::studio {
namespace {

struct StudioRigShape {
  int width, height;  // the sensor as mounted (studio8 is portrait)
  double hfov_deg;
};

void expectStudioRig(const std::string& file, size_t cameras, const StudioRigShape& shape) {
  const Rig rig = Rig::load(test::sourceDir() + "/config/" + file);
  ASSERT_EQ(rig.cameras.size(), cameras) << file;
  ASSERT_TRUE(rig.capture_volume.has_value()) << file;
  checkRigSeesVolume(rig, *rig.capture_volume, file);  // throws when not
  const Eigen::Vector3d centre = rig.capture_volume->center();
  for (const Camera& cam : rig.cameras) {
    EXPECT_EQ(cam.width, shape.width);
    EXPECT_EQ(cam.height, shape.height);
    const double hfov = 2 * std::atan(cam.width / 2.0 / cam.fx) * 180 / M_PI;
    EXPECT_NEAR(hfov, shape.hfov_deg, 1) << cam.name;
    EXPECT_FALSE(cam.distortion.isZero()) << cam.name;
    EXPECT_LT(std::abs(cam.distortion.k1), 0.1) << cam.name << ": small radial distortion";
    const Eigen::Vector3d c = cam.center();
    EXPECT_GT(c.z(), 2.0) << cam.name << " hangs above the performer's head";
    const double r = (c - centre).head<2>().norm();
    EXPECT_GT(r, 1.7) << cam.name;
    EXPECT_LT(r, 2.4) << cam.name << ": a room about 4 m across";
    // Looking down at the volume: the optical axis points below the horizon, at the centre.
    const Eigen::Vector3d axis = cam.world_from_cam().linear().col(2);
    EXPECT_LT(axis.z(), -0.3) << cam.name;
    Eigen::Vector2d px;
    ASSERT_TRUE(cam.project(centre, &px));
    EXPECT_TRUE(cam.inImage(px, -100)) << cam.name;
    lensLimits(cam);  // renderable lens
  }
}

TEST(StudioRigs, ShippedRigsAreStudioRigs) {
  expectStudioRig("rig-studio8.json", 8, {768, 1024, 61});
  expectStudioRig("rig-studio4.json", 4, {1024, 768, 60});
}

// The eight-camera rig's capture volume holds every built-in motion: the jump's raised hands
// (2.38 m), the wave's arm swung out sideways, the crouch's and the landing's arms.
TEST(StudioRigs, EightCameraVolumeHoldsTheBuiltinMotions) {
  const Rig rig = Rig::load(test::sourceDir() + "/config/rig-studio8.json");
  const Eigen::AlignedBox3d volume = *rig.capture_volume;
  const Eigen::Vector2d centre = volume.center().head<2>();
  const double radius = volume.sizes().head<2>().minCoeff() / 2;  // the performer's cylinder
  const auto actor = loadActor("builtin", {});
  for (const MotionInfo& m : actor->motions()) {
    double reach = 0, top = 0;
    for (int k = 0; k <= 16; ++k) {
      const PosedActor p = actor->pose(m.name, m.duration_s * k / 16);
      for (const Eigen::Vector3f& v : p.mesh.positions) {
        reach = std::max(reach, (v.head<2>().cast<double>() - centre).norm());
        top = std::max<double>(top, v.z());
      }
    }
    std::printf("%-8s reaches %.3f m from the centre, %.3f m high\n", m.name.c_str(), reach, top);
    EXPECT_LE(reach, radius) << m.name;
    EXPECT_LE(top, volume.max().z()) << m.name;
  }
}

TEST(StudioRigs, MakeRingRigMatchesTheShippedRigs) {
  // config/rig-studio8.json is `mugen-capture make-rig --out config/rig-studio8.json`;
  // rig-studio4.json the command in docs/virtual-studio.md.
  RingRigSpec four;
  four.name = "studio4";
  four.cameras = 4;
  four.first_azimuth_deg = 45;
  four.camera_heights_m = {3.0};
  four.aim_heights_m = {1.0};
  four.width = 1024;
  four.height = 768;
  four.hfov_deg = 60;
  four.volume_half_m = 0.55;
  four.volume_top_m = 1.9;
  // rig-studio12.json: rig-studio8's cameras, then four at knee height on a wider ring.
  RingRigSpec twelve;
  twelve.name = "studio12";
  twelve.cameras = 12;
  twelve.azimuths_deg = {22.5, 67.5, 112.5, 157.5, 202.5, 247.5, 292.5, 337.5, 0, 90, 180, 270};
  twelve.ring_radii_m = {2.1, 2.1, 2.1, 2.1, 2.1, 2.1, 2.1, 2.1, 2.7, 2.7, 2.7, 2.7};
  twelve.camera_heights_m = {2.8, 2.2, 2.8, 2.2, 2.8, 2.2, 2.8, 2.2, 0.5, 0.5, 0.5, 0.5};
  twelve.aim_heights_m = {1.3, 1.3, 1.3, 1.3, 1.3, 1.3, 1.3, 1.3, 1.1, 1.1, 1.1, 1.1};
  for (const auto& [file, spec] : {std::pair<std::string, RingRigSpec>{"rig-studio8.json", {}},
                                   {"rig-studio4.json", four},
                                   {"rig-studio12.json", twelve}}) {
    const Rig shipped = Rig::load(test::sourceDir() + "/config/" + file);
    const Rig made = makeRingRig(spec);
    ASSERT_EQ(made.cameras.size(), shipped.cameras.size()) << file;
    for (size_t i = 0; i < made.cameras.size(); ++i) {
      EXPECT_EQ(made.cameras[i].name, shipped.cameras[i].name);
      EXPECT_LT((made.cameras[i].center() - shipped.cameras[i].center()).norm(), 1e-9) << file;
      EXPECT_NEAR(made.cameras[i].fx, shipped.cameras[i].fx, 1e-9) << file;
      EXPECT_EQ(made.cameras[i].width, shipped.cameras[i].width) << file;
      EXPECT_LT((made.cameras[i].cam_from_world.linear() - shipped.cameras[i].cam_from_world.linear())
                    .norm(),
                1e-9)
          << file;
    }
    EXPECT_LT((made.capture_volume->min() - shipped.capture_volume->min()).norm(), 1e-12) << file;
    EXPECT_LT((made.capture_volume->max() - shipped.capture_volume->max()).norm(), 1e-12) << file;
  }
}

// Two tiers: even cameras at the first height, odd ones at the second, each aimed at its own
// point; every camera sees the performer's cylinder but not every corner of the box.
TEST(StudioRigs, TiersAndTheCylinderCheck) {
  const Rig rig = makeRingRig({});
  for (size_t i = 0; i < rig.cameras.size(); ++i)
    EXPECT_NEAR(rig.cameras[i].center().z(), i % 2 ? 2.2 : 2.8, 1e-12) << rig.cameras[i].name;
  checkRigSeesVolume(rig, *rig.capture_volume, "studio8");
  try {
    checkRigSeesBox(rig, *rig.capture_volume, "studio8");
    FAIL() << "every camera sees the box's corners too: the cylinder check is not what decides";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("does not see the whole box"), std::string::npos)
        << e.what();
  }
  RingRigSpec bad;
  bad.camera_heights_m = {2.8, -1};
  EXPECT_THROW(makeRingRig(bad), Error);
  bad.camera_heights_m = {};
  EXPECT_THROW(makeRingRig(bad), Error);
  RingRigSpec azimuths;  // one azimuth per camera, or none
  azimuths.azimuths_deg = {0, 90, 180};
  try {
    makeRingRig(azimuths);
    FAIL() << "three azimuths for eight cameras were taken";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("3 azimuths for 8 cameras"), std::string::npos)
        << e.what();
  }
  azimuths.azimuths_deg = {10, 20, 30, 40, 50, 60, 70, 80};
  azimuths.ring_radii_m = {2.1, 2.5};
  const Rig fan = makeRingRig(azimuths);
  for (size_t i = 0; i < fan.cameras.size(); ++i) {
    const Eigen::Vector3d c = fan.cameras[i].center();
    EXPECT_NEAR(c.head<2>().norm(), i % 2 ? 2.5 : 2.1, 1e-12) << fan.cameras[i].name;
    EXPECT_NEAR(std::atan2(c.y(), c.x()) * 180 / M_PI, 10.0 * (i + 1), 1e-9) << fan.cameras[i].name;
  }
  azimuths.ring_radii_m = {2.1, 0};
  EXPECT_THROW(makeRingRig(azimuths), Error);
}

SimRecordOptions baseOptions(const test::TempDir& tmp) {
  SimRecordOptions o;
  o.motion = "idle";
  o.frames = 1;
  o.rig_path = test::sourceDir() + "/config/rig-studio4.json";
  o.out_dir = tmp.str("take");
  o.progress = false;
  return o;
}

std::string errorOf(const SimRecordOptions& o) {
  try {
    recordSimTake(o);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(StudioRecord, BadActorFileIsAClearError) {
  test::TempDir tmp;
  const std::string bad = tmp.str("broken.glb");
  writeFileAtomic(bad, "glTF\x02\0\0\0 this is not a binary glTF container");
  SimRecordOptions o = baseOptions(tmp);
  o.actor = bad;
  const std::string what = errorOf(o);
  EXPECT_NE(what.find("broken.glb"), std::string::npos) << what;
  o.actor = tmp.str("missing.glb");
  EXPECT_NE(errorOf(o).find("missing.glb"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(tmp.str("take/take.json")));
}

TEST(StudioRecord, UnknownMotionListsTheKnownOnes) {
  test::TempDir tmp;
  SimRecordOptions o = baseOptions(tmp);
  o.motion = "moonwalk";
  const std::string what = errorOf(o);
  EXPECT_NE(what.find("unknown motion 'moonwalk'"), std::string::npos) << what;
  EXPECT_NE(what.find("walk"), std::string::npos) << what;
  EXPECT_NE(what.find("builtin"), std::string::npos) << what;
}

TEST(StudioRecord, RigThatDoesNotSeeTheVolumeIsAClearError) {
  test::TempDir tmp;
  RingRigSpec spec;
  spec.cameras = 4;
  spec.hfov_deg = 25;  // too narrow for the volume
  const Rig narrow = makeRingRig(spec);
  const std::string path = tmp.str("narrow.json");
  narrow.save(path);
  SimRecordOptions o = baseOptions(tmp);
  o.rig_path = path;
  const std::string what = errorOf(o);
  EXPECT_NE(what.find("narrow.json"), std::string::npos) << what;
  EXPECT_NE(what.find("does not see the capture volume"), std::string::npos) << what;
  EXPECT_NE(what.find("cam00"), std::string::npos) << what;
  // A camera facing away: its corners are behind it.
  Rig away = makeRingRig({.cameras = 4});
  away.cameras[2].cam_from_world =
      Eigen::Isometry3d(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY())) * away.cameras[2].cam_from_world;
  away.save(path);
  const std::string what2 = errorOf(o);
  EXPECT_NE(what2.find("cam02"), std::string::npos) << what2;
  EXPECT_NE(what2.find("behind the camera"), std::string::npos) << what2;
}

TEST(StudioRecord, BadNumbersAreRejected) {
  test::TempDir tmp;
  SimRecordOptions o = baseOptions(tmp);
  o.frames = 0;
  EXPECT_NE(errorOf(o).find("--frames"), std::string::npos);
  o = baseOptions(tmp);
  o.fps = -5;
  EXPECT_NE(errorOf(o).find("--fps"), std::string::npos);
  o = baseOptions(tmp);
  o.start_s = std::nan("");
  EXPECT_NE(errorOf(o).find("--start"), std::string::npos);
  o = baseOptions(tmp);
  o.image_scale = 0;
  EXPECT_NE(errorOf(o).find("--image-scale"), std::string::npos);
}

// --image-scale films through the same cameras at another resolution: sizes and intrinsics
// scale and every world point lands on the same spot of the picture.
TEST(StudioRecord, ImageScaleShrinksEveryCamera) {
  const Rig full = Rig::load(test::sourceDir() + "/config/rig-studio4.json");
  const Rig small = scaleRigImages(full, 0.25);
  ASSERT_EQ(small.cameras.size(), full.cameras.size());
  for (size_t c = 0; c < full.cameras.size(); ++c) {
    const Camera& f = full.cameras[c];
    const Camera& q = small.cameras[c];
    EXPECT_EQ(q.width, f.width / 4);
    EXPECT_EQ(q.height, f.height / 4);
    EXPECT_DOUBLE_EQ(q.fx, f.fx / 4);
    EXPECT_EQ(q.distortion.k1, f.distortion.k1);
    const Eigen::Vector3d p(0.1, -0.2, 1.0);
    Eigen::Vector2d pf, pq;
    ASSERT_TRUE(f.project(p, &pf));
    ASSERT_TRUE(q.project(p, &pq));
    EXPECT_NEAR((pq.x() + 0.5) * 4, pf.x() + 0.5, 1e-6);
    EXPECT_NEAR((pq.y() + 0.5) * 4, pf.y() + 0.5, 1e-6);
  }
  for (const double bad : {0.0, -1.0, std::nan(""), 5.0, 1e-4}) {
    try {
      scaleRigImages(full, bad);
      ADD_FAILURE() << bad;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("--image-scale"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(scaleRigImages(full, 1).cameras[0].width, full.cameras[0].width);
}

TEST(StudioRecord, CommandLineErrorsAreOneLine) {
  test::TempDir tmp;
  std::string out;
  const std::string exe = test::binDir() + "/capture/mugen-capture";
  const int rc = test::runCommand(exe + " record --backend sim --actor builtin --motion moonwalk --frames 2 --rig " +
                                      test::sourceDir() + "/config/rig-studio4.json --out " + tmp.str("t"),
                                  &out);
  EXPECT_EQ(rc, 1) << out;
  EXPECT_NE(out.find("mugen-capture: error:"), std::string::npos) << out;
  EXPECT_NE(out.find("moonwalk"), std::string::npos) << out;
  out.clear();
  EXPECT_EQ(test::runCommand(exe + " motions --actor builtin", &out), 0) << out;
  EXPECT_NE(out.find("walk"), std::string::npos) << out;
  out.clear();
  EXPECT_EQ(test::runCommand(exe + " record --help", &out), 0) << out;
  EXPECT_NE(out.find("--actor"), std::string::npos) << out;
}

}  // namespace
}  // namespace mugen::studio
