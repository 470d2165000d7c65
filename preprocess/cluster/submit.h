// `mugen-preprocess submit`: preprocessing as Slurm jobs (docs/cluster.md). Per take, one array
// job reconstructs the chunks (one task per frame range) and a merge job, dependent on the array
// (afterok), joins them into the take's clip; a link job, dependent on every merge, builds the
// graph (with many clip pairs: the link's stages, matching and transition clips as array jobs,
// each stage afterok on the one before). Everything lives in the output folder, which every node must see:
//   plan.json jobs.json            what was planned and every submission's job ids
//   slurm/*.sh                     the batch scripts
//   chunks/<take>/<a>-<b>.clip     chunks (with their .chunk.json manifests)
//   clips/<take>.clip graph/       the merged clips and the motion graph
//   link-parts/                    a split link's partial results
//   logs/ status/ reports/         Slurm's output per task, failure notes, every step's --report
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace mugen::cluster {

struct SlurmOptions {
  std::string partition, account, time, mem;
  int cpus_per_task = 2;
  int link_cpus_per_task = 0;  // 0: cpus_per_task
  std::vector<std::string> extra;  // --sbatch-arg, passed to every sbatch as they are
};

struct SubmitOptions {
  std::vector<std::string> takes;
  std::string out;
  std::string config;                // reconstruction config file ("" for the defaults)
  std::optional<double> voxel_size;  // overrides the config
  int frames_per_task = 0;           // 0: chosen per take (defaultFramesPerTask)
  bool link = true;
  std::vector<std::string> link_args;  // passed to `mugen-preprocess link`
  // The link is split into stages run as array tasks (docs/cluster.md) when the ordered clip
  // pairs (clips squared) are at least this many (0: never split).
  int link_split_pairs = 16;
  int link_tasks = 0;  // transition-building tasks of a split link (0: one per ordered clip pair, at most 64)
  SlurmOptions slurm;
  std::string binary;  // mugen-preprocess as the nodes run it; "" for this program
  bool dry_run = false;
};

// About 1024 camera images per task (128 frames of an 8-camera take), with the take's chunks of
// equal length.
int defaultFramesPerTask(uint32_t frames, size_t cameras);

// Plans, writes the scripts and submits (or, with dry_run, prints the sbatch commands). Returns
// the report; its "jobs" are what `follow` watches.
nlohmann::json submit(const SubmitOptions& options);

// Sends again what `dir` is missing: chunks without a complete manifest, merges whose clip is
// missing or whose chunks were sent again, the link when any merge was. Refuses while a
// reconstruction task of an earlier submission is queued or any of its jobs runs; cancels its
// merges and links still waiting (they may wait on a dependency that can no longer be met).
nlohmann::json resume(const std::string& dir, bool dry_run);

// Follows the jobs of the latest submission in `dir` until nothing more can run: progress with
// tasks done, running and failed; each failed task's error line and log. Cancels the jobs left
// waiting on failed ones. Returns the report; "ok" is false when anything failed.
nlohmann::json follow(const std::string& dir, double poll_seconds);

}  // namespace mugen::cluster
