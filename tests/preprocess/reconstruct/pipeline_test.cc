#include "preprocess/reconstruct/pipeline.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/clip.h"
#include "core/error.h"
#include "core/fileio.h"
#include "core/take.h"
#include "preprocess/reconstruct/carve.h"
#include "tests/preprocess/reconstruct/synthetic_take.h"
#include "tests/support/files.h"
#include "tests/support/test_support.h"

namespace mugen::reconstruct {
namespace {

namespace fs = std::filesystem;
using test::Sphere;

// A small take of a ball moving over a patterned floor plate, with a shadow beside it.
struct SyntheticTake {
  Rig rig;
  std::vector<Image> plates;
  std::vector<std::vector<Image>> frames;

  explicit SyntheticTake(int n_frames = 3) {
    rig = test::ballRig("synthetic");
    for (const Camera& c : rig.cameras) {
      Image p;
      p.width = c.width, p.height = c.height;
      p.data.resize(p.expectedSize());
      for (int y = 0; y < c.height; ++y)
        for (int x = 0; x < c.width; ++x) {
          uint8_t* q = &p.data[(static_cast<size_t>(y) * c.width + x) * 3];
          q[0] = static_cast<uint8_t>(120 + 40 * std::sin(x * 0.05));
          q[1] = static_cast<uint8_t>(110 + 30 * std::cos(y * 0.07));
          q[2] = 90;
        }
      plates.push_back(p);
    }
    for (int f = 0; f < n_frames; ++f) {
      const Sphere ball{{0.05 * f, 0, 0.4}, 0.25};
      const Sphere shadow{{0.05 * f + 0.35, 0.1, 0.0}, 0.2};  // a dark patch on the floor
      std::vector<Image> imgs;
      for (size_t c = 0; c < rig.cameras.size(); ++c) {
        Image img = plates[c];
        const Mask b = test::sphereSilhouette(rig.cameras[c], {ball});
        const Mask s = test::sphereSilhouette(rig.cameras[c], {shadow});
        for (size_t k = 0; k < b.data.size(); ++k) {
          uint8_t* q = &img.data[k * 3];
          if (b.data[k]) {
            q[0] = 230, q[1] = 120, q[2] = 40;
          } else if (s.data[k]) {
            for (int i = 0; i < 3; ++i) q[i] = static_cast<uint8_t>(q[i] * 0.6);
          }
        }
        imgs.push_back(img);
      }
      frames.push_back(imgs);
    }
  }

  TakeInfo info() const { return test::importTakeInfo(rig); }

  // missing: (frame, camera) left out of the frame set.
  void write(const std::string& dir, std::optional<std::pair<int, int>> missing = {}) const {
    TakeWriter w(dir, rig, info());
    for (size_t c = 0; c < plates.size(); ++c) w.writeBackground(c, plates[c]);
    for (size_t f = 0; f < frames.size(); ++f) {
      std::vector<std::optional<Image>> set(frames[f].begin(), frames[f].end());
      if (missing && missing->first == static_cast<int>(f)) set[missing->second].reset();
      w.writeSet(static_cast<uint32_t>(f), f / 10.0, set);
    }
    w.finish();
  }
};

ReconstructConfig testConfig(ReconstructConfig::OnError on_error = ReconstructConfig::OnError::kFail) {
  ReconstructConfig c;
  c.carve.voxel_size = 0.02;
  c.on_error = on_error;
  return c;
}

// `mugen-preprocess reconstruct DIR/take --out DIR/CLIP --config DIR/CONFIG EXTRA`: its status,
// with what it printed in *out.
int reconstructCommand(const test::TempDir& dir, const std::string& clip, const std::string& config,
                       const std::string& extra, std::string* out) {
  return test::runCommand(test::binDir() + "/preprocess/mugen-preprocess reconstruct " + dir.str("take") +
                              " --out " + dir.str(clip) + " --config " + dir.str(config) + extra + " 2>&1",
                          out);
}

ReconstructOptions options(const test::TempDir& dir) {
  return test::quietOptions(dir.str("take"), dir.str("out.clip"));
}

TEST(Pipeline, TakeToClipWithMeshColoursAndVolume) {
  test::TempDir dir;
  SyntheticTake take;
  take.write(dir.str("take"));
  const nlohmann::json report = reconstructTake(options(dir), testConfig());
  ClipReader clip(dir.str("out.clip"));
  ASSERT_EQ(clip.frameCount(), 3u);
  EXPECT_DOUBLE_EQ(clip.info().fps, 10);
  for (uint32_t i = 0; i < 3; ++i) {
    const ClipFrame f = clip.read(i, true);
    EXPECT_EQ(f.source_frame, i);
    EXPECT_TRUE(f.mesh.isClosed());
    EXPECT_EQ(f.mesh.connectedComponents(), 1) << "the shadow must not become a body";
    ASSERT_EQ(f.mesh.colors.size(), f.mesh.vertexCount());
    // The ball is orange: vertices sample its pixels, not the plate's (a few at the
    // silhouettes' rims mix in some floor).
    size_t orange = 0;
    for (const Rgb& c : f.mesh.colors)
      orange += std::abs(c[0] - 230) < 40 && std::abs(c[1] - 120) < 40 && std::abs(c[2] - 40) < 40;
    EXPECT_GT(orange, f.mesh.vertexCount() * 9 / 10);
    // The centre follows the ball.
    const Eigen::Vector3f centre = f.mesh.bounds().center();
    EXPECT_NEAR(centre.x(), 0.05 * i, 0.02);
    EXPECT_NEAR(centre.z(), 0.4, 0.03);
    auto hull = hullFromBytes(f.volume, "frame");
    EXPECT_GT(hull->activeVoxelCount(), 4000u);
    EXPECT_FALSE(f.skeleton.valid);  // no skeleton hook given
  }
  EXPECT_EQ(report["frames_written"], 3);
  EXPECT_EQ(report["frames_closed"], 3);
  EXPECT_EQ(report["frames"].size(), 3u);
  EXPECT_TRUE(report["mean_ms_per_frame"].contains("carve"));
  EXPECT_GT(report["frames"][0]["voxels"].get<size_t>(), 4000u);
}

TEST(Pipeline, FramesRangeThreadsAndSkeletonHook) {
  test::TempDir dir;
  SyntheticTake take;
  take.write(dir.str("take"));
  ReconstructOptions o = options(dir);
  parseFrameRange("1:3", &o.first_frame, &o.end_frame);
  o.threads = 1;
  int calls = 0;
  std::mutex mu;
  const SkeletonHook hook = [&](const std::vector<uint8_t>& vol, const std::string& where) {
    std::lock_guard lock(mu);
    ++calls;
    EXPECT_FALSE(vol.empty());
    EXPECT_NE(where.find("frame"), std::string::npos);
    Skeleton s;
    s.nodes.push_back({Eigen::Vector3f(0, 0, 0), SkeletonNode::Kind::kIsolated});
    return s;
  };
  reconstructTake(o, testConfig(), hook);
  EXPECT_EQ(calls, 2);
  ClipReader one(dir.str("out.clip"));
  ASSERT_EQ(one.frameCount(), 2u);
  EXPECT_EQ(one.read(0).source_frame, 1u);
  EXPECT_TRUE(one.readSkeleton(1).valid);
  const ClipFrame a = one.read(1, true);

  // The same frames on all threads give the same clip contents.
  o.threads = 0;
  o.out_path = dir.str("b.clip");
  reconstructTake(o, testConfig());
  const ClipFrame b = ClipReader(dir.str("b.clip")).read(1, true);
  EXPECT_EQ(a.mesh.positions, b.mesh.positions);
  EXPECT_EQ(a.mesh.colors, b.mesh.colors);
  EXPECT_EQ(a.mesh.triangles, b.mesh.triangles);

  uint32_t first;
  std::optional<uint32_t> end;
  parseFrameRange("4:", &first, &end);
  EXPECT_EQ(first, 4u);
  EXPECT_FALSE(end.has_value());
  parseFrameRange("7", &first, &end);
  EXPECT_EQ(*end, 8u);
  EXPECT_THROW(parseFrameRange("3:1", &first, &end), Error);
  EXPECT_THROW(parseFrameRange("a:b", &first, &end), Error);
  o.first_frame = 2, o.end_frame = 9;
  EXPECT_NE(test::expectError([&] { reconstructTake(o, testConfig()); }).find("--frames"), std::string::npos);
}

TEST(Pipeline, MissingImageNamesFrameAndCameraOrIsSkipped) {
  test::TempDir dir;
  SyntheticTake take;
  take.write(dir.str("take"), std::make_pair(1, 4));
  const std::string err = test::expectError([&] { reconstructTake(options(dir), testConfig()); });
  EXPECT_NE(err.find("frame 1"), std::string::npos) << err;
  EXPECT_NE(err.find("cam4"), std::string::npos) << err;
  EXPECT_NE(err.find("missing"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(dir.str("out.clip"))) << "a failed run leaves no clip";

  const nlohmann::json report =
      reconstructTake(options(dir), testConfig(ReconstructConfig::OnError::kSkip));
  ClipReader clip(dir.str("out.clip"));
  ASSERT_EQ(clip.frameCount(), 2u);
  EXPECT_EQ(clip.read(0).source_frame, 0u);
  EXPECT_EQ(clip.read(1).source_frame, 2u);
  ASSERT_EQ(report["skipped"].size(), 1u);
  EXPECT_EQ(report["skipped"][0]["frame"], 1);
  EXPECT_NE(report["skipped"][0]["error"].get<std::string>().find("cam4"), std::string::npos);
}

TEST(Pipeline, CorruptImageNamesFrameAndCamera) {
  test::TempDir dir;
  SyntheticTake take;
  take.write(dir.str("take"));
  // The last record of cam2's file is frame 2's image: flip a byte of its payload.
  test::flipFileByte(dir.str("take/frames/cam2.frames"), -100);
  const std::string err = test::expectError([&] { reconstructTake(options(dir), testConfig()); });
  EXPECT_NE(err.find("frame 2"), std::string::npos) << err;
  EXPECT_NE(err.find("cam2"), std::string::npos) << err;
  const nlohmann::json report =
      reconstructTake(options(dir), testConfig(ReconstructConfig::OnError::kSkip));
  EXPECT_EQ(report["frames_written"], 2);
  EXPECT_EQ(report["skipped"][0]["frame"], 2);
}

TEST(Pipeline, CorruptBackgroundPlateNamesTheCameraAndFile) {
  test::TempDir dir;
  SyntheticTake take;
  take.write(dir.str("take"));
  writeFileAtomic(dir.str("take/background/cam1.png"), "\x89PNG\r\n\x1a\n not really");
  const std::string err = test::expectError([&] { reconstructTake(options(dir), testConfig()); });
  EXPECT_NE(err.find("cam1"), std::string::npos) << err;
  EXPECT_NE(err.find("background"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(dir.str("out.clip")));
}

// The skip policy from a config file through the command line: exit 0, the bad frame in the
// report; without it, the house error line naming frame and camera, and no clip.
TEST(Pipeline, CommandLineSkipPolicyReportsTheBadFrame) {
  test::TempDir dir;
  SyntheticTake take;
  take.write(dir.str("take"), std::make_pair(2, 0));
  writeFileAtomic(dir.str("skip.json"), R"({"on_error": "skip", "carve": {"voxel_size": 0.02}})");
  writeFileAtomic(dir.str("fail.json"), R"({"carve": {"voxel_size": 0.02}})");
  std::string out;
  EXPECT_NE(reconstructCommand(dir, "a.clip", "fail.json", "", &out), 0);
  EXPECT_NE(out.find("mugen-preprocess: error: frame 2"), std::string::npos) << out;
  EXPECT_NE(out.find("cam0"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir.str("a.clip")));
  ASSERT_EQ(reconstructCommand(dir, "b.clip", "skip.json", " --report " + dir.str("r.json"), &out), 0) << out;
  const nlohmann::json r = readJsonFile(dir.str("r.json"));
  EXPECT_EQ(r["frames_written"], 2);
  ASSERT_EQ(r["skipped"].size(), 1u);
  EXPECT_EQ(r["skipped"][0]["frame"], 2);
  EXPECT_NE(r["skipped"][0]["error"].get<std::string>().find("cam0"), std::string::npos);
  EXPECT_EQ(ClipReader(dir.str("b.clip")).frameCount(), 2u);
}

TEST(Pipeline, RigThatDoesNotMatchTheTakeNamesTheCamera) {
  test::TempDir dir;
  SyntheticTake take;
  take.write(dir.str("take"));
  Rig other = take.rig;
  other.cameras[3].name = "elsewhere";
  other.save(dir.str("take/rig.json"));
  std::string err = test::expectError([&] { reconstructTake(options(dir), testConfig()); });
  EXPECT_NE(err.find("cam3"), std::string::npos) << err;

  other = take.rig;
  other.cameras[1].width = 640;
  other.save(dir.str("take/rig.json"));
  err = test::expectError([&] { reconstructTake(options(dir), testConfig()); });
  EXPECT_NE(err.find("cam1"), std::string::npos) << err;

  // No capture volume anywhere: one is derived from the cameras and the take (volume_test.cc).
  other = take.rig;
  other.capture_volume.reset();
  other.save(dir.str("take/rig.json"));
  EXPECT_EQ(reconstructTake(options(dir), testConfig())["capture_volume_source"], "derived");
}

TEST(Pipeline, CommandLineWritesClipReportAndExports) {
  test::TempDir dir;
  SyntheticTake take(2);
  take.write(dir.str("take"));
  writeFileAtomic(dir.str("config.json"), R"({"carve": {"voxel_size": 0.02}})");
  const std::string bin = test::binDir() + "/preprocess/mugen-preprocess";
  std::string out;
  ASSERT_EQ(reconstructCommand(dir, "c.clip", "config.json", " --threads 2 --report " + dir.str("r.json"), &out), 0)
      << out;
  const nlohmann::json r = readJsonFile(dir.str("r.json"));
  EXPECT_EQ(r["frames_written"], 2);
  ASSERT_EQ(test::runCommand(bin + " export " + dir.str("c.clip") + " --frame 1 --mesh " +
                                 dir.str("f.ply") + " --volume " + dir.str("f.vdb") +
                                 " --skeleton " + dir.str("s.json") + " --silhouettes " +
                                 dir.str("sil") + " --take " + dir.str("take") + " --config " +
                                 dir.str("config.json") + " --report " + dir.str("e.json") +
                                 " 2>&1",
                             &out),
            0)
      << out;
  EXPECT_TRUE(readPly(dir.str("f.ply")).isClosed());
  EXPECT_TRUE(fs::exists(dir.str("f.vdb")));
  EXPECT_TRUE(fs::exists(dir.str("sil/cam0.png")));
  EXPECT_TRUE(fs::exists(dir.str("sil/cam0_hull.png")));
  const nlohmann::json e = readJsonFile(dir.str("e.json"));
  EXPECT_GT(e["silhouettes"][0]["hull_iou"].get<double>(), 0.85);

  // Errors: the house format and a non-zero exit.
  EXPECT_NE(test::runCommand(bin + " export " + dir.str("c.clip") + " --frame 9 2>&1", &out), 0);
  EXPECT_NE(out.find("mugen-preprocess: error:"), std::string::npos) << out;
  EXPECT_NE(out.find("frame 9"), std::string::npos) << out;
  EXPECT_NE(test::runCommand(bin + " reconstruct " + dir.str("nowhere") + " --out " +
                                 dir.str("x.clip") + " 2>&1",
                             &out),
            0);
  EXPECT_NE(out.find("mugen-preprocess: error:"), std::string::npos) << out;
  EXPECT_EQ(test::runCommand(bin + " reconstruct --help >/dev/null 2>&1"), 0);
  EXPECT_EQ(test::runCommand(bin + " export --help >/dev/null 2>&1"), 0);
}

}  // namespace
}  // namespace mugen::reconstruct
