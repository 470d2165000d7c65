// The link split into stages (match, plan, build, finish as separate processes) gives the graph
// folder one `link` gives: graph.json, the tables and heatmaps byte for byte, the transition
// clips frame for frame; through Slurm as array tasks with afterok, and --resume sends only the
// missing stage tasks again.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>

#include "core/error.h"
#include "core/fileio.h"
#include "preprocess/link/link_split.h"
#include "tests/preprocess/cluster/cluster_takes.h"
#include "tests/preprocess/cluster/slurm_cluster.h"
#include "tests/support/test_support.h"

namespace mugen::test {
namespace {

namespace fs = std::filesystem;

std::string readText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// Two takes (idle, walk; 30 frames at a quarter image size), their clips and one local link.
class LinkSplit : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir;
    for (const char* m : {"idle", "walk"}) {
      const std::string take = dir_->str(std::string("takes/") + m);
      setup_error_ += recordTake(m, 30, take);
      std::string log;
      fs::create_directories(dir_->str("clips"));
      if (runCommand(preprocessBin() + " reconstruct " + take + " --out " + dir_->str(std::string("clips/") + m + ".clip") +
                         " --voxel-size 0.03",
                     &log) != 0)
        setup_error_ += log;
    }
    std::string log;
    if (runCommand(preprocessBin() + " link " + clips() + " --out " + dir_->str("local") + " --report " +
                       dir_->str("local.json"),
                   &log) != 0)
      setup_error_ += log;
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  void SetUp() override { ASSERT_EQ(setup_error_, ""); }

  static std::string clips() { return dir_->str("clips/idle.clip") + " " + dir_->str("clips/walk.clip"); }

  // Runs one stage; returns "" or its output.
  static std::string stage(const std::string& out, const std::string& args) {
    std::string log;
    const int rc = runCommand(preprocessBin() + " link " + clips() + " --out " + out + " " + args, &log);
    return rc == 0 ? "" : args + ": " + log;
  }

  // The split graph folder equals the local one: every file the local link wrote.
  static void expectSameGraphFolder(const std::string& got) {
    const std::string want = dir_->str("local");
    size_t files = 0, transitions = 0;
    for (const auto& e : fs::recursive_directory_iterator(want)) {
      if (!e.is_regular_file()) continue;
      const std::string rel = fs::relative(e.path(), want).string();
      ASSERT_TRUE(fs::exists(got + "/" + rel)) << rel;
      ++files;
      if (e.path().extension() == ".clip") {
        expectSameClip(e.path().string(), got + "/" + rel);
        ++transitions;
      } else {
        EXPECT_TRUE(readText(e.path().string()) == readText(got + "/" + rel)) << rel << " differs";
      }
    }
    EXPECT_GT(transitions, 0u);
    EXPECT_GT(files, 2 * transitions + 2);  // strips, graph.json, tables, heatmaps
  }

  static TempDir* dir_;
  static std::string setup_error_;
};

TempDir* LinkSplit::dir_ = nullptr;
std::string LinkSplit::setup_error_;

TEST(LinkSplitTasks, MatchTasksCoverEveryPairOfGroupsOnce) {
  for (int groups = 1; groups <= 6; ++groups) {
    std::set<std::pair<int, int>> seen;
    for (int k = 0; k < link::matchTaskCount(groups); ++k) {
      const auto [g, h] = link::matchTaskGroups(groups, k);
      EXPECT_LE(g, h);
      EXPECT_LT(h, groups);
      EXPECT_TRUE(seen.insert({g, h}).second);
    }
    EXPECT_EQ(seen.size(), static_cast<size_t>(groups * (groups + 1) / 2));
    const auto parts = link::clipGroups(13, groups);
    EXPECT_EQ(parts.front().first, 0);
    EXPECT_EQ(parts.back().second, 13);
    for (size_t g = 1; g < parts.size(); ++g) EXPECT_EQ(parts[g].first, parts[g - 1].second);
  }
  EXPECT_THROW(link::matchTaskGroups(3, 6), mugen::Error);
}

// Stages run by hand, the tasks out of order: the graph folder equals one link's, and the
// report's search counts are one search's.
TEST_F(LinkSplit, StagesGiveTheGraphFolderOfOneLink) {
  const std::string out = dir_->str("split"), parts = dir_->str("parts");
  const std::string common = "--parts " + parts + " --match-groups 2 --build-tasks 3";
  for (int k : {2, 0, 1}) ASSERT_EQ(stage(out, "--stage match --task " + std::to_string(k) + " " + common), "");
  ASSERT_EQ(stage(out, "--stage plan " + common), "");
  EXPECT_FALSE(fs::exists(out + "/graph.json"));  // written last, by the finish stage
  for (int k : {1, 2, 0}) ASSERT_EQ(stage(out, "--stage build --task " + std::to_string(k) + " " + common), "");
  ASSERT_EQ(stage(out, "--stage finish " + common + " --report " + dir_->str("split.json")), "");
  expectSameGraphFolder(out);
  const auto local = readJsonFile(dir_->str("local.json")), split = readJsonFile(dir_->str("split.json"));
  EXPECT_EQ(split["search"], local["search"]);
  EXPECT_EQ(split["graph"], local["graph"]);
  EXPECT_EQ(split["transitionable"], local["transitionable"]);
  EXPECT_EQ(split["transition_clips"]["transition_clips"], local["transition_clips"]["transition_clips"]);
  EXPECT_EQ(split["transition_clips"]["frames"], local["transition_clips"]["frames"]);
  EXPECT_EQ(split["split"]["build_tasks"], 3);
}

// A stage whose input part is missing names it; a part of another split is refused.
TEST_F(LinkSplit, MissingOrForeignPartsAreNamed) {
  const std::string out = dir_->str("broken"), parts = dir_->str("broken-parts");
  const std::string common = "--parts " + parts + " --match-groups 2 --build-tasks 2";
  for (int k : {0, 2}) ASSERT_EQ(stage(out, "--stage match --task " + std::to_string(k) + " " + common), "");
  std::string err = stage(out, "--stage plan " + common);
  EXPECT_NE(err.find("match-1.bin"), std::string::npos) << err;
  EXPECT_NE(err.find("match task has not run"), std::string::npos) << err;
  ASSERT_EQ(stage(out, "--stage match --task 1 " + common), "");
  ASSERT_EQ(stage(out, "--stage plan " + common), "");
  ASSERT_EQ(stage(out, "--stage build --task 0 " + common), "");
  err = stage(out, "--stage finish " + common);
  EXPECT_NE(err.find("build-1.json"), std::string::npos) << err;
  // Built as task 1 of 3, read as task 1 of 2.
  ASSERT_EQ(stage(out, "--stage build --task 1 --parts " + parts + " --match-groups 2 --build-tasks 3"), "");
  err = stage(out, "--stage finish " + common);
  EXPECT_NE(err.find("build-1.json"), std::string::npos) << err;
  EXPECT_NE(err.find("not 1 of 2"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(out + "/graph.json"));
  // A match part cut short or with a byte flipped.
  const std::string bytes = readText(parts + "/match-1.bin");
  for (size_t at : {size_t{0}, bytes.size() / 3, bytes.size() / 2, bytes.size() - 1}) {
    writeFileAtomic(parts + "/match-1.bin", bytes.substr(0, at));
    err = stage(out, "--stage plan " + common);
    EXPECT_NE(err.find("match-1.bin"), std::string::npos) << err;
    EXPECT_NE(err.find("cut short"), std::string::npos) << at << ": " << err;
  }
  std::string flipped = bytes;
  flipped[flipped.size() / 2] ^= 0x10;
  writeFileAtomic(parts + "/match-1.bin", flipped);
  err = stage(out, "--stage plan " + common);
  EXPECT_NE(err.find("match-1.bin"), std::string::npos) << err;
  EXPECT_NE(err.find("damaged"), std::string::npos) << err;
}

TEST(LinkSplitSubmit, DryRunChainsTheStagesWithAfterok) {
  TempDir dir;
  for (const char* m : {"idle", "walk"}) ASSERT_EQ(recordTake(m, 3, dir.str(m)), "");
  std::string out;
  ASSERT_EQ(runCommand(preprocessBin() + " submit " + dir.str("idle") + " " + dir.str("walk") + " --out " + dir.str("run") +
                           " --link-split-pairs 4 --link-tasks 3 --dry-run",
                       &out),
            0)
      << out;
  EXPECT_NE(out.find("LINK_MATCH=$(sbatch --parsable \"--dependency=afterok:$MERGE_1:$MERGE_3\" "
                     "--job-name=mugen-link-match --array=0-2 "),
            std::string::npos) << out;
  EXPECT_NE(out.find("LINK_PLAN=$(sbatch --parsable \"--dependency=afterok:$LINK_MATCH\""), std::string::npos) << out;
  EXPECT_NE(out.find("LINK_BUILD=$(sbatch --parsable \"--dependency=afterok:$LINK_PLAN\" --job-name=mugen-link-build "
                     "--array=0-2 "),
            std::string::npos) << out;
  EXPECT_NE(out.find("LINK_FINISH=$(sbatch --parsable \"--dependency=afterok:$LINK_BUILD\""), std::string::npos) << out;
  EXPECT_EQ(out.find("LINK=$("), std::string::npos) << out;
  for (const char* s : {"link-match.sh", "link-plan.sh", "link-build.sh", "link-finish.sh"}) {
    const std::string script = dir.str("run/slurm/") + s;
    ASSERT_TRUE(fs::exists(script)) << script;
    EXPECT_EQ(runCommand("bash -n " + script), 0) << readText(script);
    EXPECT_NE(readText(script).find("--match-groups 2 --build-tasks 3"), std::string::npos) << readText(script);
  }
  // Below the threshold: one link job.
  out.clear();
  ASSERT_EQ(runCommand(preprocessBin() + " submit " + dir.str("idle") + " " + dir.str("walk") + " --out " + dir.str("one") +
                           " --dry-run",
                       &out),
            0)
      << out;
  EXPECT_NE(out.find("LINK=$(sbatch"), std::string::npos) << out;
  EXPECT_EQ(out.find("LINK_BUILD"), std::string::npos) << out;
}

// Through Slurm: reconstruction, merges and the link stages as array tasks give the local graph
// folder; with a build part and the graph gone, --resume sends that build task and the finish.
TEST_F(LinkSplit, ThroughSlurmEqualsALocalLinkAndResumesOnlyMissingTasks) {
  SlurmCluster cluster;
  if (const std::string why = cluster.start(2); !why.empty()) GTEST_SKIP() << "Slurm cannot start here: " << why;
  const std::string run = dir_->str("slurm");
  std::string log;
  ASSERT_EQ(runCommand(preprocessBin() + " submit " + dir_->str("takes/idle") + " " + dir_->str("takes/walk") + " --out " +
                           run + " --voxel-size 0.03 --cpus-per-task 1 --link-cpus-per-task 1 --link-split-pairs 4"
                           " --link-tasks 3 --wait --poll 0.5 --report " + dir_->str("submit.json"),
                       &log),
            0)
      << log << cluster.log("slurmctld.log");
  expectSameGraphFolder(run + "/graph");
  const auto report = readJsonFile(dir_->str("submit.json"));
  EXPECT_EQ(report["tasks"], 2 * (1 + 1) + 3 + 1 + 3 + 1);  // a chunk and a merge per take, the link stages
  EXPECT_TRUE(report["follow"]["ok"].get<bool>());

  fs::remove(run + "/link-parts/build-1.json");
  fs::remove(run + "/graph/graph.json");
  fs::remove(run + "/reports/link.json");
  ASSERT_EQ(runCommand(preprocessBin() + " submit --resume " + run + " --wait --poll 0.5 --report " + dir_->str("resume.json"),
                       &log),
            0)
      << log;
  const auto resumed = readJsonFile(dir_->str("resume.json"));
  EXPECT_EQ(resumed["chunks_resubmitted"], 0);
  EXPECT_EQ(resumed["merges_resubmitted"], 0);
  EXPECT_EQ(resumed["link_tasks_resubmitted"]["match"], nlohmann::json::array());
  EXPECT_EQ(resumed["link_tasks_resubmitted"]["plan"], false);
  EXPECT_EQ(resumed["link_tasks_resubmitted"]["build"], nlohmann::json::array({1}));
  EXPECT_EQ(resumed["link_tasks_resubmitted"]["finish"], true);
  EXPECT_EQ(resumed["tasks"], 2);
  expectSameGraphFolder(run + "/graph");

  // Build tasks that cannot write their clips: --wait fails naming them and their logs, and the
  // finish is not run.
  fs::remove(run + "/link-parts/build-0.json");
  fs::remove(run + "/reports/link.json");
  fs::remove(run + "/graph/graph.json");
  fs::remove_all(run + "/graph/transitions");
  writeFileAtomic(run + "/graph/transitions", "not a folder");
  EXPECT_NE(runCommand(preprocessBin() + " submit --resume " + run + " --wait --poll 0.5 --report " +
                           dir_->str("failed.json"),
                       &log),
            0)
      << log;
  const auto failed = readJsonFile(dir_->str("failed.json"));
  ASSERT_EQ(failed["follow"]["failures"].size(), 1u) << failed.dump(1);
  EXPECT_EQ(failed["follow"]["failures"][0]["task"], "link build task 0");
  const std::string task_log = failed["follow"]["failures"][0]["log"];
  EXPECT_NE(log.find("log: " + task_log), std::string::npos) << log;
  EXPECT_NE(readText(task_log).find("transitions"), std::string::npos) << readText(task_log);
  EXPECT_EQ(failed["follow"]["not_run"], nlohmann::json::array({"link finish"}));
  EXPECT_FALSE(fs::exists(run + "/graph/graph.json"));
}

}  // namespace
}  // namespace mugen::test
