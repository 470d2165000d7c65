// `reconstruct --frames A:B --chunk` and `merge`: chunks of a take joined again give the clip a
// whole `reconstruct` writes, and merge refuses chunks that do not belong together, naming them.
#include <gtest/gtest.h>

#include <filesystem>

#include "core/fileio.h"
#include "tests/preprocess/cluster/cluster_takes.h"
#include "tests/support/test_support.h"

namespace mugen::test {
namespace {

namespace fs = std::filesystem;

std::string reconstruct(const std::string& take, const std::string& out, const std::string& extra) {
  std::string log;
  const int rc = runCommand(preprocessBin() + " reconstruct " + take + " --out " + out + " " + extra, &log);
  return rc == 0 ? "" : "reconstruct " + out + ": " + log;
}

TEST(ClusterMerge, ChunksMergeIntoTheClipAWholeReconstructWrites) {
  TempDir dir;
  const std::string take = dir.str("idle");
  ASSERT_EQ(recordTake("idle", 6, take), "");
  ASSERT_EQ(reconstruct(take, dir.str("whole.clip"), "--voxel-size 0.03"), "");
  // Chunks on one thread and on two: the frames do not depend on how the take was cut or run.
  ASSERT_EQ(reconstruct(take, dir.str("a.clip"), "--voxel-size 0.03 --chunk --frames 0:1 --threads 1"), "");
  ASSERT_EQ(reconstruct(take, dir.str("b.clip"), "--voxel-size 0.03 --chunk --frames 1:4 --threads 2"), "");
  ASSERT_EQ(reconstruct(take, dir.str("c.clip"), "--voxel-size 0.03 --chunk --frames 4: --threads 1"), "");
  EXPECT_TRUE(fs::exists(dir.str("b.clip.chunk.json")));
  std::string log;
  ASSERT_EQ(runCommand(preprocessBin() + " merge " + dir.str("c.clip") + " " + dir.str("a.clip") + " " +
                           dir.str("b.clip") + " --out " + dir.str("merged.clip") + " --report " + dir.str("merge.json"),
                       &log),
            0)
      << log;
  expectSameClip(dir.str("whole.clip"), dir.str("merged.clip"));
  const auto report = readJsonFile(dir.str("merge.json"));
  EXPECT_EQ(report["frames_written"], 6);
  EXPECT_EQ(report["chunks"].size(), 3u);
  EXPECT_EQ(report["chunks"][0]["frames"], "0:1");
}

// Each refusal names the chunk at fault and why.
TEST(ClusterMerge, RefusesChunksThatDoNotBelongTogether) {
  TempDir dir;
  const std::string idle = dir.str("idle"), walk = dir.str("walk");
  ASSERT_EQ(recordTake("idle", 4, idle), "");
  ASSERT_EQ(recordTake("walk", 4, walk), "");
  writeFileAtomic(dir.str("other.json"), R"({"carve": {"min_views": 3}})");
  const std::string v = "--voxel-size 0.03 --chunk ";
  ASSERT_EQ(reconstruct(idle, dir.str("idle_0_2.clip"), v + "--frames 0:2"), "");
  ASSERT_EQ(reconstruct(idle, dir.str("idle_2_4.clip"), v + "--frames 2:4"), "");
  ASSERT_EQ(reconstruct(idle, dir.str("idle_1_4.clip"), v + "--frames 1:4"), "");
  ASSERT_EQ(reconstruct(idle, dir.str("idle_3_4.clip"), v + "--frames 3:4"), "");
  ASSERT_EQ(reconstruct(idle, dir.str("idle_2_4_voxel.clip"), "--voxel-size 0.04 --chunk --frames 2:4"), "");
  ASSERT_EQ(reconstruct(idle, dir.str("idle_2_4_config.clip"), v + "--frames 2:4 --config " + dir.str("other.json")), "");
  ASSERT_EQ(reconstruct(walk, dir.str("walk_2_4.clip"), v + "--frames 2:4"), "");
  ASSERT_EQ(reconstruct(idle, dir.str("idle_2_4_plain.clip"), "--voxel-size 0.03 --frames 2:4"), "");

  const auto merge = [&](const std::string& second, std::string* out) {
    return runCommand(preprocessBin() + " merge " + dir.str("idle_0_2.clip") + " " + dir.str(second) + " --out " +
                          dir.str("merged.clip"),
                      out);
  };
  struct Case {
    std::string chunk, why;
  };
  const Case cases[] = {{"walk_2_4.clip", "is a chunk of take"},
                        {"idle_1_4.clip", "overlap"},
                        {"idle_3_4.clip", "gap: frames 2:3"},
                        {"idle_2_4_voxel.clip", "voxel size 0.04"},
                        {"idle_2_4_config.clip", "another config"},
                        {"idle_2_4_plain.clip", "no chunk manifest"}};
  for (const Case& c : cases) {
    std::string out;
    EXPECT_NE(merge(c.chunk, &out), 0) << c.chunk;
    EXPECT_NE(out.find("error: " + dir.str(c.chunk)), std::string::npos) << out;
    EXPECT_NE(out.find(c.why), std::string::npos) << out;
    EXPECT_FALSE(fs::exists(dir.str("merged.clip"))) << c.chunk;
  }
  std::string out;
  EXPECT_NE(runCommand(preprocessBin() + " merge " + dir.str("idle_2_4.clip") + " --out " + dir.str("merged.clip"), &out), 0);
  EXPECT_NE(out.find("gap: frames 0:2"), std::string::npos) << out;
  EXPECT_EQ(merge("idle_2_4.clip", &out), 0) << out;
  EXPECT_EQ(ClipReader(dir.str("merged.clip")).frameCount(), 4u);
}

}  // namespace
}  // namespace mugen::test
