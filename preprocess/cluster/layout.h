// Where `submit` keeps things in its output folder (see submit.h), shared by submit, resume and
// follow so that the batch scripts and the follower agree on every path.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace mugen::cluster {

struct TakePlan {
  std::string name, dir;  // dir absolute
  uint32_t frames = 0;
  std::vector<std::pair<uint32_t, uint32_t>> chunks;  // [first, end) per array task index
};

struct Layout {
  std::string root;  // absolute
  std::string plan() const { return root + "/plan.json"; }
  std::string jobs() const { return root + "/jobs.json"; }
  std::string script(const std::string& kind, const std::string& take = "") const {
    return root + "/slurm/" + kind + (take.empty() ? "" : "-" + take) + ".sh";
  }
  static std::string chunkName(uint32_t a, uint32_t b);
  std::string chunkClip(const std::string& take, uint32_t a, uint32_t b) const {
    return root + "/chunks/" + take + "/" + chunkName(a, b) + ".clip";
  }
  std::string chunkReport(const std::string& take, uint32_t a, uint32_t b) const {
    return root + "/reports/" + take + "/" + chunkName(a, b) + ".json";
  }
  // Written by a batch script whose step failed: {"exit", "log", "host"}.
  std::string chunkFailed(const std::string& take, uint32_t a, uint32_t b) const {
    return root + "/status/" + take + "/" + chunkName(a, b) + ".failed";
  }
  std::string clip(const std::string& take) const { return root + "/clips/" + take + ".clip"; }
  std::string mergeReport(const std::string& take) const { return root + "/reports/merge-" + take + ".json"; }
  std::string mergeFailed(const std::string& take) const { return root + "/status/merge-" + take + ".failed"; }
  std::string graph() const { return root + "/graph"; }
  std::string linkReport() const { return root + "/reports/link.json"; }
  std::string linkFailed() const { return root + "/status/link.failed"; }
  // Slurm's --output for each kind of job; %A_%a (array) or %j is filled in by Slurm.
  std::string reconstructLog(const std::string& take, const std::string& job, const std::string& task) const {
    return root + "/logs/reconstruct-" + take + "-" + job + "_" + task + ".log";
  }
  std::string mergeLog(const std::string& take, const std::string& job) const {
    return root + "/logs/merge-" + take + "-" + job + ".log";
  }
  std::string linkLog(const std::string& job) const { return root + "/logs/link-" + job + ".log"; }
  // A link split into stages (docs/cluster.md): the stages' partial results, and per stage
  // ("match", "plan", "build", "finish"; task < 0 for the single jobs) its report, failure note
  // and log. The finish stage's report is linkReport().
  std::string linkParts() const { return root + "/link-parts"; }
  static std::string stageName(const std::string& stage, int task) {
    return "link-" + stage + (task >= 0 ? "-" + std::to_string(task) : "");
  }
  std::string stageReport(const std::string& stage, int task) const {
    return stage == "finish" ? linkReport() : root + "/reports/" + stageName(stage, task) + ".json";
  }
  std::string stageFailed(const std::string& stage, int task) const {
    return stage == "finish" ? linkFailed() : root + "/status/" + stageName(stage, task) + ".failed";
  }
  std::string stageLog(const std::string& stage, const std::string& job, int task) const {
    return root + "/logs/link-" + stage + "-" + job + (task >= 0 ? "_" + std::to_string(task) : "") + ".log";
  }
};

std::vector<TakePlan> takesFromPlan(const nlohmann::json& plan);

}  // namespace mugen::cluster
