// The virtual studio's command-line contract: the shipped rigs, and clear errors for a bad
// actor file, an unknown motion and a rig whose cameras do not see the capture volume.
#include <gtest/gtest.h>

#include <cmath>

#include "capture/studio/lens.h"
#include "capture/studio/rig_builder.h"
#include "capture/studio/sim_record.h"
#include "core/error.h"
#include "core/fileio.h"
#include "core/rig.h"
#include "tests/support/test_support.h"

namespace mugen::studio {
namespace {

void expectStudioRig(const std::string& file, size_t cameras) {
  const Rig rig = Rig::load(test::sourceDir() + "/config/" + file);
  ASSERT_EQ(rig.cameras.size(), cameras) << file;
  ASSERT_TRUE(rig.capture_volume.has_value()) << file;
  checkRigSeesVolume(rig, *rig.capture_volume, file);  // throws when not
  const Eigen::Vector3d centre = rig.capture_volume->center();
  for (const Camera& cam : rig.cameras) {
    EXPECT_EQ(cam.width, 1024);
    EXPECT_EQ(cam.height, 768);
    const double hfov = 2 * std::atan(cam.width / 2.0 / cam.fx) * 180 / M_PI;
    EXPECT_NEAR(hfov, 60, 3) << cam.name;
    EXPECT_FALSE(cam.distortion.isZero()) << cam.name;
    EXPECT_LT(std::abs(cam.distortion.k1), 0.1) << cam.name << ": small radial distortion";
    const Eigen::Vector3d c = cam.center();
    EXPECT_GT(c.z(), 2.2) << cam.name << " hangs high";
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
  expectStudioRig("rig-studio8.json", 8);
  expectStudioRig("rig-studio4.json", 4);
}

TEST(StudioRigs, MakeRingRigMatchesTheShippedEightCameraRig) {
  // config/rig-studio8.json is `mugen-capture make-rig --out config/rig-studio8.json`.
  const Rig shipped = Rig::load(test::sourceDir() + "/config/rig-studio8.json");
  const Rig made = makeRingRig({});
  ASSERT_EQ(made.cameras.size(), shipped.cameras.size());
  for (size_t i = 0; i < made.cameras.size(); ++i) {
    EXPECT_EQ(made.cameras[i].name, shipped.cameras[i].name);
    EXPECT_LT((made.cameras[i].center() - shipped.cameras[i].center()).norm(), 1e-9);
    EXPECT_NEAR(made.cameras[i].fx, shipped.cameras[i].fx, 1e-9);
  }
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
