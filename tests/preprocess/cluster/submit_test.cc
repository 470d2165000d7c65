// `mugen-preprocess submit` against a real one-node Slurm cluster (slurm_cluster.h): the clips and
// the graph equal a local run's; a cancelled array task is sent again by --resume and nothing
// else is; a failing task makes --wait fail naming the take, the frame and the log, and no merge
// runs. The dry run needs no cluster.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include "core/fileio.h"
#include "tests/preprocess/cluster/cluster_takes.h"
#include "tests/preprocess/cluster/slurm_cluster.h"
#include "tests/support/files.h"
#include "tests/support/test_support.h"

namespace mugen::test {
namespace {

namespace fs = std::filesystem;

constexpr const char* kVoxel = "0.03";

#define MUGEN_START_SLURM(cluster)                                  \
  SlurmCluster cluster;                                             \
  if (const std::string why = cluster.start(2); !why.empty())       \
  GTEST_SKIP() << "Slurm cannot start here: " << why

std::string localReconstruct(const std::string& take, const std::string& clip) {
  std::string log;
  fs::create_directories(fs::path(clip).parent_path());
  return runCommand(preprocessBin() + " reconstruct " + take + " --out " + clip + " --voxel-size " + kVoxel, &log) == 0
             ? ""
             : log;
}

std::string readText(const std::string& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// squeue's "JOB_TASK|STATE" lines for every job, no header.
std::string queue() {
  std::string out;
  runCommand("squeue --noheader --array --states=all --format='%i|%T|%r'", &out);
  return out;
}

TEST(ClusterSubmit, DryRunWritesTheScriptsAndPrintsTheSbatchCommands) {
  TempDir dir;
  ASSERT_EQ(recordTake("idle", 5, dir.str("idle")), "");
  std::string out;
  ASSERT_EQ(runCommand(preprocessBin() + " submit " + dir.str("idle") + " --out " + dir.str("run") +
                           " --frames-per-task 2 --partition studio --account lab --time 00:30:00 --mem 4G"
                           " --cpus-per-task 3 --sbatch-arg=--qos=low --dry-run",
                       &out),
            0)
      << out;
  EXPECT_NE(out.find("RECONSTRUCT_0=$(sbatch --parsable --job-name=mugen-reconstruct-idle --array=0-2 "),
            std::string::npos) << out;
  EXPECT_NE(out.find("--partition=studio --account=lab --time=00:30:00 --mem=4G --cpus-per-task=3 --qos=low"),
            std::string::npos) << out;
  EXPECT_NE(out.find("--dependency=afterok:$RECONSTRUCT_0"), std::string::npos) << out;
  EXPECT_NE(out.find("LINK=$(sbatch --parsable \"--dependency=afterok:$MERGE_1\""), std::string::npos) << out;
  for (const char* s : {"reconstruct-idle.sh", "merge-idle.sh", "link.sh"}) {
    const std::string script = dir.str("run/slurm/") + s;
    ASSERT_TRUE(fs::exists(script)) << script;
    EXPECT_EQ(runCommand("bash -n " + script), 0) << readText(script);
  }
  EXPECT_NE(readText(dir.str("run/slurm/reconstruct-idle.sh")).find("FIRST=(0 2 4)"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir.str("run/plan.json")));  // a real submit may still follow
}

// Two takes through Slurm give the clips and the graph a local reconstruct and link give.
TEST(ClusterSubmitIntegration, ClipsAndGraphEqualALocalRun) {
  MUGEN_START_SLURM(cluster);
  TempDir dir;
  for (const char* m : {"idle", "walk"}) ASSERT_EQ(recordTake(m, 10, dir.str(std::string("takes/") + m)), "");
  for (const char* m : {"idle", "walk"})
    ASSERT_EQ(localReconstruct(dir.str(std::string("takes/") + m), dir.str(std::string("local/clips/") + m + ".clip")), "");
  std::string log;
  ASSERT_EQ(runCommand(preprocessBin() + " link " + dir.str("local/clips/idle.clip") + " " + dir.str("local/clips/walk.clip") +
                           " --no-heatmaps --out " + dir.str("local/graph"),
                       &log),
            0)
      << log;
  ASSERT_EQ(runCommand(preprocessBin() + " submit " + dir.str("takes/idle") + " " + dir.str("takes/walk") + " --out " +
                           dir.str("slurm") + " --voxel-size " + kVoxel +
                           " --frames-per-task 4 --cpus-per-task 1 --link-cpus-per-task 2 --link-arg=--no-heatmaps"
                           " --wait --poll 0.5 --report " + dir.str("submit.json"),
                       &log),
            0)
      << log << cluster.log("slurmctld.log");
  for (const char* m : {"idle", "walk"})
    expectSameClip(dir.str(std::string("local/clips/") + m + ".clip"), dir.str(std::string("slurm/clips/") + m + ".clip"));
  EXPECT_EQ(readText(dir.str("slurm/graph/graph.json")), readText(dir.str("local/graph/graph.json")));
  const auto report = readJsonFile(dir.str("submit.json"));
  EXPECT_EQ(report["tasks"], 3 + 3 + 2 + 1);  // chunks 0:4 4:8 8:10 per take, two merges, the link
  EXPECT_TRUE(report["follow"]["ok"].get<bool>());
}

// One array task cancelled while it runs; --resume sends that task alone (and the merge).
TEST(ClusterSubmitIntegration, ResumeSendsOnlyTheCancelledTask) {
  MUGEN_START_SLURM(cluster);
  TempDir dir;
  ASSERT_EQ(recordTake("walk", 12, dir.str("walk")), "");
  ASSERT_EQ(localReconstruct(dir.str("walk"), dir.str("local/walk.clip")), "");
  // The nodes run the program through a wrapper that holds chunk 0:3 while a hold file exists, so
  // task 0 is still running when it is cancelled however fast the machine is.
  const std::string hold = dir.str("hold"), wrapper = dir.str("hold-chunk-0.sh");
  {
    std::ofstream(hold) << "held\n";
    std::ofstream w(wrapper);
    w << "#!/bin/bash\nfor a in \"$@\"; do\n  if [ \"$a\" = 0:3 ]; then while [ -e '" << hold
      << "' ]; do sleep 0.1; done; fi\ndone\nexec '" << preprocessBin() << "' \"$@\"\n";
  }
  fs::permissions(wrapper, fs::perms::owner_exec, fs::perm_options::add);
  std::string log;
  ASSERT_EQ(runCommand(preprocessBin() + " submit " + dir.str("walk") + " --out " + dir.str("run") + " --voxel-size " +
                           kVoxel + " --frames-per-task 3 --cpus-per-task 1 --no-link --binary " + wrapper,
                       &log),
            0)
      << log;
  const std::string job = readJsonFile(dir.str("run/jobs.json"))["submissions"][0]["jobs"][0]["id"];
  // Cancel task 0 once it runs (tasks 2 and 3 wait for the two CPUs).
  std::string q;
  for (int i = 0; i < 300 && (q = queue()).find(job + "_0|RUNNING") == std::string::npos; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  ASSERT_NE(q.find(job + "_0|RUNNING"), std::string::npos) << q;
  ASSERT_EQ(runCommand("scancel " + job + "_0"), 0);
  for (int i = 0; i < 600; ++i) {
    q = queue();
    if (q.find("|RUNNING") == std::string::npos && q.find("PENDING|Resources") == std::string::npos &&
        q.find("PENDING|Priority") == std::string::npos && q.find("PENDING|None") == std::string::npos)
      break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_NE(q.find(job + "_0|CANCELLED"), std::string::npos) << q;
  EXPECT_FALSE(fs::exists(dir.str("run/chunks/walk/000000-000003.clip.chunk.json")));
  fs::remove(hold);
  ASSERT_EQ(runCommand(preprocessBin() + " submit --resume " + dir.str("run") + " --wait --poll 0.5 --report " +
                           dir.str("resume.json"),
                       &log),
            0)
      << log;
  const auto report = readJsonFile(dir.str("resume.json"));
  EXPECT_EQ(report["chunks_resubmitted"], 1);
  EXPECT_EQ(report["chunks_done"], 3);
  EXPECT_EQ(report["chunks_resubmitted_by_take"]["walk"], nlohmann::json::array({0}));
  EXPECT_EQ(report["stale_jobs_cancelled"].size(), 1u);  // the merge waiting on the cancelled task
  EXPECT_EQ(report["tasks"], 2);                          // that chunk and the merge
  expectSameClip(dir.str("local/walk.clip"), dir.str("run/clips/walk.clip"));
}

// A corrupt frame in one chunk with on_error "fail": --wait fails naming the take, the frame and
// the log; the merge never runs.
TEST(ClusterSubmitIntegration, FailedTaskNamesTakeFrameAndLogAndNoMergeRuns) {
  MUGEN_START_SLURM(cluster);
  TempDir dir;
  ASSERT_EQ(recordTake("idle", 6, dir.str("idle")), "");
  // The last record of cam03's file is frame 5's image: flip a byte of its payload.
  mugen::test::flipFileByte(dir.str("idle/frames/cam03.frames"), -100);
  writeFileAtomic(dir.str("fail.json"), R"({"on_error": "fail"})");
  std::string out;
  EXPECT_NE(runCommand(preprocessBin() + " submit " + dir.str("idle") + " --out " + dir.str("run") + " --voxel-size " +
                           kVoxel + " --config " + dir.str("fail.json") +
                           " --frames-per-task 3 --cpus-per-task 1 --wait --poll 0.5 --report " + dir.str("r.json"),
                       &out),
            0);
  EXPECT_NE(out.find("take idle, frames 3:6"), std::string::npos) << out;
  EXPECT_NE(out.find("frame 5"), std::string::npos) << out;
  const auto report = readJsonFile(dir.str("r.json"));
  ASSERT_EQ(report["follow"]["failures"].size(), 1u) << report.dump(1);
  const std::string log = report["follow"]["failures"][0]["log"];
  EXPECT_NE(out.find("log: " + log), std::string::npos) << out;
  EXPECT_NE(readText(log).find("frame 5"), std::string::npos) << log;
  EXPECT_TRUE(fs::exists(dir.str("run/chunks/idle/000000-000003.clip.chunk.json")));
  EXPECT_FALSE(fs::exists(dir.str("run/chunks/idle/000003-000006.clip.chunk.json")));
  // The merge and the link were cancelled while they waited: no clip, no merge log.
  EXPECT_EQ(report["follow"]["not_run"].size(), 2u);
  EXPECT_FALSE(fs::exists(dir.str("run/clips/idle.clip")));
  for (const auto& e : fs::directory_iterator(dir.str("run/logs")))
    EXPECT_EQ(e.path().filename().string().rfind("merge-", 0), std::string::npos) << e.path();
}

}  // namespace
}  // namespace mugen::test
