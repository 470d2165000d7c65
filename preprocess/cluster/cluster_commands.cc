#include "preprocess/cluster/cluster_commands.h"

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <iostream>

#include "core/cli.h"
#include "core/error.h"
#include "core/report.h"
#include "preprocess/cluster/chunk.h"
#include "preprocess/cluster/submit.h"

namespace mugen::cluster {
namespace {

void runOrExit(const std::function<int()>& body) {
  const int rc = runMain("preprocess", body);
  if (rc != 0) throw CLI::RuntimeError(rc);
}

// What --wait found: every failure with its error and log, then the exit status.
int reportFollow(const nlohmann::json& f) {
  for (const auto& x : f["failures"])
    std::fprintf(stderr, "mugen-preprocess: error: %s\n", x["error"].get<std::string>().c_str());
  if (f["ok"].get<bool>()) {
    spdlog::info("submit: all {} tasks done in {:.1f} s", f["tasks"].get<size_t>(), f["wait_s"].get<double>());
    return 0;
  }
  std::fprintf(stderr, "mugen-preprocess: error: %s: %zu of %zu tasks failed, %zu not run; after fixing, "
                       "`mugen-preprocess submit --resume %s` sends what is missing\n",
               f["dir"].get<std::string>().c_str(), f["failed"].get<size_t>(), f["tasks"].get<size_t>(),
               f["not_run"].size(), f["dir"].get<std::string>().c_str());
  return 1;
}

}  // namespace

void addSubmitCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "submit",
      "Sends reconstruction and linking to a Slurm cluster: per take an array job reconstructs chunks of "
      "frames, a merge job joins them into the take's clip, and a link job (or, with many clip pairs, the link's "
      "stages as array jobs) builds the graph (docs/cluster.md).");
  auto opt = std::make_shared<SubmitOptions>();
  struct Extra {
    std::string resume, report;
    bool wait = false, no_link = false;
    double poll = 2;
  };
  auto ex = std::make_shared<Extra>();
  cmd->add_option("TAKE_DIR", opt->takes, "Take folders (one clip each)");
  cmd->add_option("--out", opt->out, "Output folder, shared by every node (chunks, clips, graph, logs)");
  cmd->add_option("--resume", ex->resume, "Send again what this earlier --out folder is missing or failed");
  cmd->add_option("--config", opt->config, "Reconstruction config JSON (docs/reconstruction.md)");
  cmd->add_option("--voxel-size", opt->voxel_size, "Voxel edge in metres (overrides the config)");
  cmd->add_option("--frames-per-task", opt->frames_per_task,
                  "Frames per array task (default: about 1024 camera images per task, equal chunks per take)");
  cmd->add_option("--partition", opt->slurm.partition, "sbatch --partition");
  cmd->add_option("--account", opt->slurm.account, "sbatch --account");
  cmd->add_option("--time", opt->slurm.time, "sbatch --time (per task)");
  cmd->add_option("--mem", opt->slurm.mem, "sbatch --mem (per task)");
  cmd->add_option("--cpus-per-task", opt->slurm.cpus_per_task, "sbatch --cpus-per-task for reconstruction tasks")
      ->capture_default_str();
  cmd->add_option("--link-cpus-per-task", opt->slurm.link_cpus_per_task,
                  "sbatch --cpus-per-task for the link job (default: --cpus-per-task)");
  cmd->add_option("--sbatch-arg", opt->slurm.extra, "Any other sbatch option, passed as it is (repeatable)");
  cmd->add_option("--link-arg", opt->link_args, "An option for `mugen-preprocess link` (repeatable)");
  cmd->add_option("--link-split-pairs", opt->link_split_pairs,
                  "Split the link into array tasks (matching, transition clips) from this many ordered clip pairs "
                  "(clips squared; 0: never)")
      ->capture_default_str();
  cmd->add_option("--link-tasks", opt->link_tasks,
                  "Transition-building tasks of a split link (default: one per ordered clip pair, at most 64)");
  cmd->add_flag("--no-link", ex->no_link, "Reconstruct and merge only");
  cmd->add_option("--binary", opt->binary, "mugen-preprocess as the nodes run it (default: this program)");
  cmd->add_flag("--dry-run", opt->dry_run, "Write the batch scripts and print the sbatch commands; submit nothing");
  cmd->add_flag("--wait", ex->wait, "Follow the jobs until they end; exit non-zero when any failed");
  cmd->add_option("--poll", ex->poll, "Seconds between looks at the queue with --wait")->capture_default_str();
  cmd->add_option("--report", ex->report, "Write a JSON report here");
  cmd->callback([opt, ex] {
    runOrExit([&] {
      MUGEN_CHECK(ex->resume.empty() != opt->takes.empty(), "submit",
                  "give either TAKE_DIR... with --out, or --resume DIR");
      MUGEN_CHECK(ex->poll > 0, "--poll", "must be positive");
      opt->link = !ex->no_link;
      nlohmann::json report;
      if (ex->resume.empty()) {
        report = submit(*opt);
      } else {
        report = resume(ex->resume, opt->dry_run);
      }
      int rc = 0;
      if (ex->wait && !opt->dry_run) {
        report["follow"] = follow(report["dir"].get<std::string>(), ex->poll);
        rc = reportFollow(report["follow"]);
      }
      writeReport(ex->report, report);
      return rc;
    });
  });
}

void addMergeCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "merge",
      "Joins the chunks of one take (`reconstruct --frames A:B --chunk`) into one clip, the same clip a whole "
      "`reconstruct` writes. Refuses chunks of other takes, configs or voxel sizes, overlaps and gaps.");
  struct Args {
    std::vector<std::string> chunks;
    std::string out, report;
  };
  auto args = std::make_shared<Args>();
  cmd->add_option("CHUNK_CLIP", args->chunks, "Chunk clips, any order (each with its .chunk.json)")->required();
  cmd->add_option("--out", args->out, "Clip file to write")->required();
  cmd->add_option("--report", args->report, "Write a JSON report here");
  cmd->callback([args] {
    runOrExit([&] {
      const nlohmann::json report = mergeChunks(args->chunks, args->out);
      writeReport(args->report, report);
      spdlog::info("merged {} chunks into {} ({} frames)", report["chunks"].size(), args->out,
                   report["frames_written"].get<uint32_t>());
      return 0;
    });
  });
}

}  // namespace mugen::cluster
