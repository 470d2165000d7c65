// `reconstruct --follow`: a take written set by set while the follower reconstructs it must end
// as the same clip a plain reconstruct of the finished take writes.
#include "preprocess/reconstruct/follow.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <thread>

#include "core/clip.h"
#include "core/error.h"
#include "core/take.h"
#include "preprocess/reconstruct/carve.h"
#include "tests/preprocess/reconstruct/synthetic_take.h"
#include "tests/support/test_support.h"

namespace mugen::reconstruct {
namespace {

// A ball crossing a patterned floor, seen by six cameras; plates and frames as RGB8.
struct BallTake {
  Rig rig;
  std::vector<Image> plates;

  BallTake() {
    rig = test::ballRig("follow");
    for (const Camera& c : rig.cameras) {
      Image p;
      p.width = c.width, p.height = c.height;
      p.data.resize(p.expectedSize());
      for (size_t k = 0; k < p.data.size(); ++k) p.data[k] = static_cast<uint8_t>(90 + (k / 3 % 320 / 10 % 2) * 40);
      plates.push_back(p);
    }
  }

  std::vector<std::optional<Image>> set(int f) const {
    const test::Sphere ball{{-0.2 + 0.05 * f, 0.02 * f, 0.4}, 0.22};
    std::vector<std::optional<Image>> out;
    for (size_t c = 0; c < rig.cameras.size(); ++c) {
      Image img = plates[c];
      const Mask m = test::sphereSilhouette(rig.cameras[c], {ball});
      for (size_t k = 0; k < m.data.size(); ++k)
        if (m.data[k]) img.data[3 * k] = 230, img.data[3 * k + 1] = 120, img.data[3 * k + 2] = 40;
      out.emplace_back(std::move(img));
    }
    return out;
  }

  TakeInfo info() const { return test::importTakeInfo(rig); }
};

ReconstructOptions options(const std::string& take, const std::string& out) {
  ReconstructOptions o = test::quietOptions(take, out);
  o.threads = 2;
  return o;
}

}  // namespace

TEST(Follow, GrowingTakeEndsAsTheClipOfThePlainReconstruct) {
  test::TempDir dir;
  const BallTake scene;
  constexpr int kFrames = 8;
  ReconstructConfig config;
  config.carve.voxel_size = 0.02;
  // The recorder: take.json "recording" at once, then one set every 0.3 s.
  std::thread recorder([&] {
    TakeWriter w(dir.str("take"), scene.rig, scene.info());
    for (size_t c = 0; c < scene.plates.size(); ++c) w.writeBackground(c, scene.plates[c]);
    for (int f = 0; f < kFrames; ++f) {
      std::this_thread::sleep_for(std::chrono::milliseconds(300));
      w.writeSet(static_cast<uint32_t>(f), f / 10.0, scene.set(f));
    }
    w.finish();
  });
  FollowOptions fo;
  fo.poll_s = 0.05;
  fo.nice = 0;
  nlohmann::json followed;
  try {
    followed = followTake(options(dir.str("take"), dir.str("followed.clip")), config, nullptr, fo);
  } catch (...) {
    recorder.join();
    throw;
  }
  recorder.join();
  const nlohmann::json plain = reconstructTake(options(dir.str("take"), dir.str("plain.clip")), config);

  // The follower was at work before the take ended, and knew it.
  EXPECT_EQ(followed["follow"]["take_status"], "complete");
  EXPECT_EQ(followed["follow"]["take_frame_sets"], kFrames);
  EXPECT_LT(followed["follow"]["behind_at_take_end_frames"].get<int>(), kFrames);
  EXPECT_GE(followed["follow"]["clip_complete_after_take_end_s"].get<double>(), 0);
  EXPECT_EQ(followed["frames_written"], plain["frames_written"]);

  ClipReader a(dir.str("followed.clip")), b(dir.str("plain.clip"));
  ASSERT_EQ(a.frameCount(), static_cast<uint32_t>(kFrames));
  ASSERT_EQ(b.frameCount(), a.frameCount());
  EXPECT_EQ(a.info().name, b.info().name);
  EXPECT_EQ(a.info().fps, b.info().fps);
  for (uint32_t i = 0; i < a.frameCount(); ++i) {
    const ClipFrame fa = a.read(i, true), fb = b.read(i, true);
    EXPECT_EQ(fa.source_frame, i);
    EXPECT_EQ(fa.source_frame, fb.source_frame);
    EXPECT_EQ(fa.timestamp, fb.timestamp);
    EXPECT_GT(fa.mesh.vertexCount(), 100u) << "frame " << i;
    EXPECT_EQ(fa.mesh.positions, fb.mesh.positions) << "frame " << i;
    EXPECT_EQ(fa.mesh.colors, fb.mesh.colors) << "frame " << i;
    EXPECT_EQ(fa.mesh.triangles, fb.mesh.triangles) << "frame " << i;
    // The grids' streams carry a random UUID each: compare their voxels.
    const auto ha = hullFromBytes(fa.volume, "followed"), hb = hullFromBytes(fb.volume, "plain");
    EXPECT_EQ(ha->activeVoxelCount(), hb->activeVoxelCount()) << "frame " << i;
    EXPECT_EQ(ha->evalActiveVoxelBoundingBox(), hb->evalActiveVoxelBoundingBox()) << "frame " << i;
    EXPECT_EQ(fa.skeleton.valid, fb.skeleton.valid);
  }
  // The follower's snapshot folder is gone.
  for (const auto& e : std::filesystem::directory_iterator(dir.str()))
    EXPECT_EQ(e.path().filename().string().find(".follow-"), std::string::npos) << e.path();
}

// Told to stop while the take is still being recorded, the follower finishes what it has in
// flight, writes no clip, leaves no snapshot behind, and reports how far it got.
TEST(Follow, StoppedFollowerReportsHowFarItGotAndWritesNoClip) {
  test::TempDir dir;
  const BallTake scene;
  ReconstructConfig config;
  config.carve.voxel_size = 0.02;
  // The take stays "recording" until the follower has returned (stop alone would also let the
  // recorder finish the take while the follower still looks at it).
  std::atomic<bool> stop{false}, recorded{false}, followed{false};
  std::thread recorder([&] {
    TakeWriter w(dir.str("take"), scene.rig, scene.info());
    for (size_t c = 0; c < scene.plates.size(); ++c) w.writeBackground(c, scene.plates[c]);
    for (int f = 0; f < 4; ++f) w.writeSet(static_cast<uint32_t>(f), f / 10.0, scene.set(f));
    recorded = true;
    while (!followed) std::this_thread::sleep_for(std::chrono::milliseconds(20));  // still recording
    w.finish();
  });
  std::thread stopper([&] {
    while (!recorded) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    std::this_thread::sleep_for(std::chrono::milliseconds(2500));
    stop = true;
  });
  FollowOptions fo;
  fo.poll_s = 0.05;
  fo.nice = 0;
  fo.stop = &stop;
  nlohmann::json r;
  try {
    r = followTake(options(dir.str("take"), dir.str("out.clip")), config, nullptr, fo);
  } catch (...) {
    stop = followed = true;
    stopper.join();
    recorder.join();
    throw;
  }
  followed = true;
  stopper.join();
  recorder.join();
  const auto& f = r["follow"];
  EXPECT_TRUE(f["stopped"].get<bool>()) << f.dump();
  EXPECT_EQ(f["take_status"], "recording") << f.dump();
  // It had 4 sets; what it had not reconstructed when it stopped, it was behind by.
  const int done = f["frames_reconstructed"].get<int>();
  EXPECT_LE(done, 4) << f.dump();
  EXPECT_EQ(f["behind_when_stopped_frames"].get<int>(), 4 - done) << f.dump();
  if (done > 0) {
    EXPECT_GT(f["core_s_per_set"].get<double>(), 0) << f.dump();
  }
  EXPECT_NEAR(f["cores_to_keep_up"].get<double>(), 10 * f["core_s_per_set"].get<double>(), 1e-9) << f.dump();
  EXPECT_TRUE(f["clip_complete_after_take_end_s"].is_null()) << f.dump();
  EXPECT_EQ(r["frames_written"].get<int>(), 0);
  EXPECT_FALSE(std::filesystem::exists(dir.str("out.clip")));
  for (const auto& e : std::filesystem::directory_iterator(dir.str()))
    EXPECT_EQ(e.path().filename().string().find(".follow-"), std::string::npos) << e.path();
}

TEST(Follow, ATakeThatNeverStartsIsNamed) {
  test::TempDir dir;
  FollowOptions fo;
  fo.start_timeout_s = 0.2;
  fo.poll_s = 0.05;
  fo.nice = 0;
  try {
    followTake(options(dir.str("nothing"), dir.str("out.clip")), ReconstructConfig{}, nullptr, fo);
    FAIL() << "followed a take that does not exist";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(dir.str("nothing")), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("no take.json"), std::string::npos) << e.what();
  }
}

}  // namespace mugen::reconstruct
