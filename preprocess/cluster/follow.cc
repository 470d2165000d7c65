// `submit --wait`: follows the latest submission's tasks through squeue and the files the tasks
// leave (chunk manifests, merge and link reports, failure notes) until nothing more can run.
#include <spdlog/spdlog.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <thread>

#include "core/error.h"
#include "core/fileio.h"
#include "core/progress.h"
#include "core/report.h"
#include "preprocess/cluster/chunk.h"
#include "preprocess/cluster/layout.h"
#include "preprocess/cluster/slurm.h"
#include "preprocess/cluster/submit.h"
#include "preprocess/link/link_split.h"

namespace fs = std::filesystem;

namespace mugen::cluster {
namespace {

enum class State { kPending, kRunning, kDone, kFailed, kBlocked };

struct Task {
  std::string what;     // "take walk, frames 0:25", "merge of take walk", "link"
  std::string job, key;  // key: squeue's id ("12_3" or "13")
  std::string log, failed_note;
  std::function<bool()> done;
  State state = State::kPending;
  std::string slurm_state;
  std::vector<size_t> deps;  // tasks this one waits on (afterok)
  int completed_without_output = 0;  // polls seen COMPLETED with no output yet (shared FS lag)
  std::string error;
};

std::vector<Task> tasksOf(const Layout& L, const std::vector<TakePlan>& takes, const nlohmann::json& submission) {
  std::map<std::string, const TakePlan*> by_name;
  for (const auto& t : takes) by_name[t.name] = &t;
  std::vector<Task> out;
  std::map<std::string, std::vector<size_t>> take_tasks;  // a take's chunk tasks
  std::vector<size_t> merges, link_before;
  bool link_seen = false;
  for (const auto& j : submission["jobs"]) {
    if (j["kind"].get<std::string>().rfind("link-", 0) == 0 && !link_seen) {
      link_seen = true;
      link_before = merges;
    }
    const std::string kind = j["kind"], id = j["id"];
    if (kind == "reconstruct") {
      const TakePlan& t = *by_name.at(j["take"].get<std::string>());
      for (const auto& ti : j["tasks"]) {
        const int i = ti.get<int>();
        const auto [a, b] = t.chunks.at(static_cast<size_t>(i));
        Task k;
        k.what = "take " + t.name + ", frames " + std::to_string(a) + ":" + std::to_string(b);
        k.job = id;
        k.key = id + "_" + std::to_string(i);
        k.log = L.reconstructLog(t.name, id, std::to_string(i));
        k.failed_note = L.chunkFailed(t.name, a, b);
        const std::string clip = L.chunkClip(t.name, a, b);
        k.done = [clip] { return chunkDone(clip); };
        take_tasks[t.name].push_back(out.size());
        out.push_back(std::move(k));
      }
    } else if (kind == "merge") {
      const std::string take = j["take"];
      Task k;
      k.what = "merge of take " + take;
      k.job = k.key = id;
      k.log = L.mergeLog(take, id);
      k.failed_note = L.mergeFailed(take);
      const std::string rep = L.mergeReport(take), clip = L.clip(take);
      k.done = [rep, clip] { return fs::exists(rep) && fs::exists(clip); };
      k.deps = take_tasks[take];
      merges.push_back(out.size());
      out.push_back(std::move(k));
    } else if (kind.rfind("link-", 0) == 0) {
      // A split link's stage: each waits on the stage sent before it (or the merges).
      const std::string stage = kind.substr(5);
      std::vector<int> ids = {-1};
      if (j.contains("tasks")) ids = j["tasks"].get<std::vector<int>>();
      std::vector<size_t> mine;
      for (int i : ids) {
        Task k;
        k.what = "link " + stage + (i >= 0 ? " task " + std::to_string(i) : "");
        k.job = id;
        k.key = i >= 0 ? id + "_" + std::to_string(i) : id;
        k.log = L.stageLog(stage, id, i);
        k.failed_note = L.stageFailed(stage, i);
        const std::string parts = L.linkParts(), report = L.linkReport();
        if (stage == "match") k.done = [parts, i] { return fs::exists(link::matchPartPath(parts, i)); };
        if (stage == "plan") k.done = [parts] { return fs::exists(link::planPath(parts)); };
        if (stage == "build") k.done = [parts, i] { return fs::exists(link::buildPartPath(parts, i)); };
        if (stage == "finish") k.done = [report] { return fs::exists(report); };
        k.deps = link_before;
        mine.push_back(out.size());
        out.push_back(std::move(k));
      }
      link_before = mine;
    } else {
      Task k;
      k.what = "link";
      k.job = k.key = id;
      k.log = L.linkLog(id);
      k.failed_note = L.linkFailed();
      const std::string rep = L.linkReport();
      k.done = [rep] { return fs::exists(rep); };
      k.deps = merges;
      out.push_back(std::move(k));
    }
  }
  return out;
}

// The lines of a task's log that say what went wrong (mugen's "error:" lines, slurmstepd's).
std::string errorLines(const std::string& log) {
  std::ifstream in(log);
  if (!in) return "(no log yet)";
  std::string line, last, errors;
  int n = 0;
  while (std::getline(in, line)) {
    if (!line.empty()) last = line;
    if (line.find("error:") != std::string::npos || line.find("CANCELLED") != std::string::npos ||
        line.find("oom") != std::string::npos) {
      errors += (errors.empty() ? "" : "\n    ") + line;
      if (++n >= 4) break;
    }
  }
  return errors.empty() ? last : errors;
}

void update(Task& k, const std::map<std::string, QueueEntry>& queue, double elapsed) {
  if (k.done()) {
    k.state = State::kDone;
    return;
  }
  const auto it = queue.find(k.key);
  if (it != queue.end()) k.slurm_state = it->second.state;
  const bool noted = fs::exists(k.failed_note);
  if (noted || (it != queue.end() && finalState(it->second.state) && it->second.state != "COMPLETED")) {
    k.state = State::kFailed;
    std::string exit;
    if (noted) {
      try {
        exit = ", exit " + std::to_string(readJsonFile(k.failed_note).at("exit").get<int>());
      } catch (const std::exception&) {
      }
    }
    // The note may be seen before Slurm has ended the task: name only a final state.
    const std::string state = finalState(k.slurm_state) ? ", " + k.slurm_state : "";
    k.error = k.what + " (Slurm task " + k.key + state + exit +
              "): " + errorLines(k.log) + "\n    log: " + k.log;
    return;
  }
  if (it == queue.end()) {
    // Forgotten by Slurm (MinJobAge) or lost, with nothing left behind.
    if (elapsed > 30) {
      k.state = State::kFailed;
      k.error = k.what + " (Slurm task " + k.key + "): Slurm no longer knows the task and it left no output\n    log: " + k.log;
    }
    return;
  }
  const QueueEntry& e = it->second;
  if (e.state == "COMPLETED") {
    // Ended well but its output is not visible: give a shared filesystem a few polls.
    if (++k.completed_without_output > 5) {
      k.state = State::kFailed;
      k.error = k.what + " (Slurm task " + k.key + ", COMPLETED): its output is missing\n    log: " + k.log;
    }
    return;
  }
  if (e.state == "PENDING" && e.reason == "DependencyNeverSatisfied")
    k.state = State::kBlocked;
  else
    k.state = e.state == "RUNNING" || e.state == "COMPLETING" ? State::kRunning : State::kPending;
}

}  // namespace

nlohmann::json follow(const std::string& dir, double poll_seconds) {
  Stopwatch sw;
  Layout L{fs::absolute(dir).lexically_normal().string()};
  while (L.root.size() > 1 && L.root.back() == '/') L.root.pop_back();
  MUGEN_CHECK(fs::is_regular_file(L.plan()) && fs::is_regular_file(L.jobs()), L.root, "no plan.json and jobs.json: nothing was submitted here");
  const std::vector<TakePlan> takes = takesFromPlan(readJsonFile(L.plan()));
  const nlohmann::json all = readJsonFile(L.jobs());
  MUGEN_CHECK(!all["submissions"].empty(), L.jobs(), "no submission recorded");
  std::vector<Task> tasks = tasksOf(L, takes, all["submissions"].back());
  std::vector<std::string> ids;
  for (const auto& j : all["submissions"].back()["jobs"]) ids.push_back(j["id"].get<std::string>());

  Progress progress("slurm tasks", tasks.size());
  size_t done = 0, failed = 0;
  for (;;) {
    const auto queue = squeue(ids);
    size_t running = 0, blocked = 0, settled = 0, now_done = 0;
    failed = 0;
    for (Task& k : tasks) {
      if (k.state != State::kDone && k.state != State::kFailed) {
        const State before = k.state;
        update(k, queue, sw.seconds());
        if (k.state == State::kFailed && before != State::kFailed) spdlog::error("failed: {}", k.error);
        // Waiting on a failed or blocked task: Slurm may still say "Dependency" for a while.
        if (k.state == State::kPending)
          for (size_t d : k.deps)
            if (tasks[d].state == State::kFailed || tasks[d].state == State::kBlocked) k.state = State::kBlocked;
      }
      now_done += k.state == State::kDone;
      failed += k.state == State::kFailed;
      running += k.state == State::kRunning;
      blocked += k.state == State::kBlocked;
      settled += k.state == State::kDone || k.state == State::kFailed || k.state == State::kBlocked;
    }
    if (now_done > done) progress.tick(now_done - done);
    done = now_done;
    std::string note = std::to_string(running) + " running, " + std::to_string(failed) + " failed";
    if (blocked) note += ", " + std::to_string(blocked) + " blocked";
    progress.setNote(note);
    if (settled == tasks.size()) break;
    std::this_thread::sleep_for(std::chrono::duration<double>(poll_seconds));
  }
  progress.finish();

  // Jobs that wait on a failed one would wait forever: cancel them.
  std::vector<std::string> cancelled;
  nlohmann::json failures = nlohmann::json::array(), blocked = nlohmann::json::array();
  for (const Task& k : tasks) {
    if (k.state == State::kBlocked) {
      cancelled.push_back(k.key);
      blocked.push_back(k.what);
    }
    if (k.state == State::kFailed)
      failures.push_back({{"task", k.what}, {"slurm_id", k.key}, {"slurm_state", k.slurm_state}, {"log", k.log},
                          {"error", k.error}});
  }
  scancel(cancelled);
  for (const auto& b : blocked)
    spdlog::warn("not run: {} (it depends on a failed task; fix it and `submit --resume {}`)", b.get<std::string>(), L.root);
  return {{"command", "follow"}, {"dir", L.root}, {"ok", failures.empty() && blocked.empty()},
          {"tasks", tasks.size()}, {"done", done}, {"failed", failures.size()}, {"not_run", blocked},
          {"failures", failures}, {"wait_s", sw.seconds()}};
}

}  // namespace mugen::cluster
