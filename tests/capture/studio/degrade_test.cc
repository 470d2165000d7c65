// Real-camera conditions in the virtual studio (capture/studio/degrade.h): lens blur, sensor
// noise, exposure between cameras and over time, and an H.264 round trip; the small 4-camera rig
// config/rig-small4.json; and a take recorded with all of them.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "capture/studio/degrade.h"
#include "capture/studio/rig_builder.h"
#include "capture/studio/sim_record.h"
#include "core/error.h"
#include "core/fileio.h"
#include "core/rig.h"
#include "core/take.h"
#include "tests/support/test_support.h"

namespace mugen::studio {
namespace {

namespace fs = std::filesystem;

Image flat(int w, int h, uint8_t v) {
  Image img;
  img.width = w, img.height = h;
  img.data.assign(img.expectedSize(), v);
  return img;
}

// A moving pattern: frame k's stripes shifted k pixels, so frames differ and order shows.
Image pattern(int w, int h, int k) {
  Image img = flat(w, h, 0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int ch = 0; ch < 3; ++ch)
        img.data[(static_cast<size_t>(y) * w + x) * 3 + ch] = static_cast<uint8_t>(
            128 + 100 * std::sin(0.2 * (x + 3 * k) + 0.7 * ch) * std::cos(0.15 * y));
  return img;
}

double psnr(const Image& a, const Image& b) {
  double se = 0;
  for (size_t i = 0; i < a.data.size(); ++i) {
    const double d = static_cast<double>(a.data[i]) - b.data[i];
    se += d * d;
  }
  const double mse = se / static_cast<double>(a.data.size());
  return mse == 0 ? INFINITY : 10 * std::log10(255.0 * 255.0 / mse);
}

std::string errorOf(const DegradeOptions& o, const Rig& rig) {
  try {
    checkDegradeOptions(o, rig);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(Degrade, BadValuesNameTheOption) {
  const Rig rig = Rig::load(test::sourceDir() + "/config/rig-small4.json");
  EXPECT_EQ(errorOf({}, rig), "");
  DegradeOptions o;
  o.blur_sigma_px = -1;
  EXPECT_NE(errorOf(o, rig).find("--blur"), std::string::npos);
  o = {};
  o.noise_sigma = std::nan("");
  EXPECT_NE(errorOf(o, rig).find("--noise"), std::string::npos);
  o = {};
  o.exposure_spread_stops = 5;
  EXPECT_NE(errorOf(o, rig).find("--exposure-spread"), std::string::npos);
  o = {};
  o.exposure_drift_stops = -0.1;
  EXPECT_NE(errorOf(o, rig).find("--exposure-drift"), std::string::npos);
  o = {};
  o.exposure_period_s = 0;
  EXPECT_NE(errorOf(o, rig).find("--exposure-period"), std::string::npos);
  // 4:2:0 video needs even sizes: the error names the option and the camera.
  o = {};
  o.lossy_video = true;
  EXPECT_EQ(errorOf(o, rig), "");
  const Rig odd = scaleRigImages(rig, 0.51);  // 326 x 245
  const std::string what = errorOf(o, odd);
  EXPECT_NE(what.find("--lossy-video"), std::string::npos) << what;
  EXPECT_NE(what.find("cam00"), std::string::npos) << what;
}

// A step edge blurred with sigma s rises from 10% to 90% over 2.56 s pixels (a Gaussian's CDF).
TEST(Degrade, BlurSpreadsAnEdgeBySigma) {
  Image img = flat(64, 8, 20);
  for (int y = 0; y < 8; ++y)
    for (int x = 32; x < 64; ++x)
      for (int ch = 0; ch < 3; ++ch) img.data[(static_cast<size_t>(y) * 64 + x) * 3 + ch] = 220;
  DegradeOptions o;
  o.blur_sigma_px = 2;
  degradeImage(&img, o, 0, 0, 0);
  auto at = [&](int x) { return static_cast<double>(img.data[(4 * 64 + x) * 3]); };
  int x10 = -1, x90 = -1;
  for (int x = 0; x < 64; ++x) {
    if (x10 < 0 && at(x) > 20 + 0.1 * 200) x10 = x;
    if (x90 < 0 && at(x) > 20 + 0.9 * 200) x90 = x;
  }
  EXPECT_NEAR(x90 - x10, 2.56 * 2, 1.5);
  EXPECT_NEAR(at(0), 20, 1);
  EXPECT_NEAR(at(63), 220, 1);
}

TEST(Degrade, NoiseHasItsSigmaAndRepeatsWithTheSeed) {
  DegradeOptions o;
  o.noise_sigma = 4;
  Image a = flat(200, 100, 128), b = a, c = a;
  degradeImage(&a, o, 1, 7, 0);
  degradeImage(&b, o, 1, 7, 0);
  degradeImage(&c, o, 1, 8, 0);
  double s = 0, ss = 0;
  for (uint8_t v : a.data) s += v, ss += static_cast<double>(v) * v;
  const double n = static_cast<double>(a.data.size());
  EXPECT_NEAR(s / n, 128, 0.1);
  EXPECT_NEAR(std::sqrt(ss / n - (s / n) * (s / n)), 4, 0.1);
  EXPECT_EQ(a.data, b.data);  // same seed, camera and frame
  EXPECT_NE(a.data, c.data);  // another frame, other noise
}

TEST(Degrade, ExposureDiffersBetweenCamerasAndDriftsOverTime) {
  DegradeOptions o;
  EXPECT_EQ(exposureGain(o, 2, 3.0), 1.0);
  o.exposure_spread_stops = 0.5;
  double lo = 1e9, hi = 0;
  for (size_t c = 0; c < 8; ++c) {
    const double g = exposureGain(o, c, 0);
    EXPECT_GE(g, std::exp2(-0.5) - 1e-12);
    EXPECT_LE(g, std::exp2(0.5) + 1e-12);
    EXPECT_EQ(g, exposureGain(o, c, 5.0)) << "no drift asked";
    lo = std::min(lo, g), hi = std::max(hi, g);
  }
  EXPECT_GT(hi / lo, 1.2) << "eight cameras' gains spread over the asked range";
  o.exposure_drift_stops = 0.3;
  double dlo = 1e9, dhi = 0;
  for (int k = 0; k < 100; ++k) {
    const double t = k * o.exposure_period_s / 100;
    const double g = exposureGain(o, 1, t);
    EXPECT_NEAR(g, exposureGain(o, 1, t + o.exposure_period_s), 1e-9) << "periodic";
    dlo = std::min(dlo, g), dhi = std::max(dhi, g);
  }
  EXPECT_NEAR(std::log2(dhi / dlo), 0.6, 0.01) << "swings +-0.3 stops";
  // A gain g in linear light scales 8-bit encoded values by g^(1/2.2).
  DegradeOptions one;
  one.exposure_spread_stops = 1;
  Image img = flat(4, 4, 100);
  degradeImage(&img, one, 0, 0, 0);
  EXPECT_NEAR(img.data[0], 100 * std::pow(exposureGain(one, 0, 0), 1 / 2.2), 0.51);
}

// Real H.264 through OpenCV's FFmpeg writer and reader: close to the frames, not equal, in order.
TEST(Degrade, LossyVideoRoundTripKeepsFramesInOrder) {
  test::TempDir dir;
  Rig rig;
  Camera cam;
  cam.name = "c0";
  cam.width = 96, cam.height = 64;
  rig.cameras = {cam};
  constexpr int kFrames = 6;
  {
    LossyVideo video(dir.str("v"), rig, 10);
    for (int k = 0; k < kFrames; ++k) video.write(0, pattern(96, 64, k));
    video.finishWriting();
    for (int k = 0; k < kFrames; ++k) {
      const Image back = video.read(0);
      ASSERT_EQ(back.width, 96);
      ASSERT_EQ(back.height, 64);
      const double same = psnr(back, pattern(96, 64, k));
      EXPECT_GT(same, 28) << "frame " << k;
      EXPECT_LT(same, 60) << "frame " << k << ": lossy, not a copy";
      if (k > 0) {
        EXPECT_GT(same, psnr(back, pattern(96, 64, k - 1)) + 3) << "frame " << k;
      }
    }
    EXPECT_THROW(video.read(0), Error);  // past the end, named
  }
  EXPECT_TRUE(fs::is_empty(dir.str("v"))) << "the videos are removed";
  const Image one = h264RoundTrip(pattern(96, 64, 0), dir.str("p"), "plate");
  EXPECT_GT(psnr(one, pattern(96, 64, 0)), 28);
  EXPECT_LT(psnr(one, pattern(96, 64, 0)), 60);
}

// The small studio: four 640x480 cameras about 5.8 m from the centre, at 1.6-2.1 m, looking
// slightly down, with a pixel of about 1.2 cm at the centre.
TEST(StudioRigs, SmallFourCameraRigIsLikeASmallRealStudio) {
  const Rig rig = Rig::load(test::sourceDir() + "/config/rig-small4.json");
  ASSERT_EQ(rig.cameras.size(), 4u);
  ASSERT_TRUE(rig.capture_volume.has_value());
  checkRigSeesVolume(rig, *rig.capture_volume, "rig-small4.json");
  for (const Camera& cam : rig.cameras) {
    EXPECT_EQ(cam.width, 640);
    EXPECT_EQ(cam.height, 480);
    const Eigen::Vector3d c = cam.center();
    EXPECT_NEAR(c.head<2>().norm(), 5.8, 0.2) << cam.name;
    EXPECT_GE(c.z(), 1.6 - 1e-9) << cam.name;
    EXPECT_LE(c.z(), 2.1 + 1e-9) << cam.name;
    const Eigen::Vector3d axis = cam.world_from_cam().linear().col(2);
    EXPECT_LT(axis.z(), -0.05) << cam.name << " looks down";
    EXPECT_GT(axis.z(), -0.25) << cam.name << " only slightly";
    EXPECT_NEAR(c.head<2>().norm() / cam.fx, 0.0118, 0.001) << cam.name << ": metres per pixel";
  }
}

// A take recorded with every condition: pictures close to the clean take's but not equal, the
// exposure visibly different between cameras, the ground truth untouched, no video left over.
TEST(StudioRecord, RealCameraConditionsChangeThePicturesNotTheTruth) {
  test::TempDir dir;
  SimRecordOptions o;
  o.motion = "wave";
  o.frames = 2;
  o.fps = 5;
  o.rig_path = test::sourceDir() + "/config/rig-small4.json";
  o.image_scale = 0.5;
  o.samples = 1;
  o.progress = false;
  o.out_dir = dir.str("clean");
  recordSimTake(o);
  o.out_dir = dir.str("real");
  o.noise_sigma = 2;
  o.degrade.blur_sigma_px = 0.8;
  o.degrade.exposure_spread_stops = 0.4;
  o.degrade.exposure_drift_stops = 0.2;
  o.degrade.lossy_video = true;
  recordSimTake(o);
  EXPECT_FALSE(fs::exists(dir.str("real/lossy")));
  const TakeReader clean(dir.str("clean")), real(dir.str("real"));
  ASSERT_EQ(real.frameCount(), 2u);
  for (uint32_t f = 0; f < 2; ++f)
    for (size_t c = 0; c < 4; ++c) {
      const Image a = *clean.readImage(f, c), b = *real.readImage(f, c);
      ASSERT_EQ(a.width, b.width);
      const double p = psnr(a, b);
      EXPECT_GT(p, 15) << "frame " << f << " camera " << c;
      EXPECT_LT(p, 40) << "frame " << f << " camera " << c;
    }
  const Image pa = *clean.background(0), pb = *real.background(0);
  EXPECT_LT(psnr(pa, pb), 45) << "the plates went through the same camera";
  // Ground truth is the same scene.
  const std::string m = "ground_truth/masks/cam01/frame_000001.png";
  EXPECT_EQ(readFileBytes(dir.str("clean/" + m)), readFileBytes(dir.str("real/" + m)));
}

TEST(StudioRecord, BadDegradationNamesTheOption) {
  test::TempDir dir;
  SimRecordOptions o;
  o.motion = "wave";
  o.frames = 1;
  o.rig_path = test::sourceDir() + "/config/rig-small4.json";
  o.progress = false;
  o.out_dir = dir.str("t");
  o.degrade.blur_sigma_px = -2;
  try {
    recordSimTake(o);
    FAIL() << "accepted --blur -2";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--blur"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir.str("t/take.json")));
}

}  // namespace
}  // namespace mugen::studio
