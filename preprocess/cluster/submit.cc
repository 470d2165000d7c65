#include "preprocess/cluster/submit.h"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <set>
#include <sstream>

#include "core/error.h"
#include "core/fileio.h"
#include "core/take.h"
#include "preprocess/cluster/chunk.h"
#include "preprocess/cluster/layout.h"
#include "preprocess/cluster/slurm.h"
#include "preprocess/link/link_split.h"

namespace fs = std::filesystem;

namespace mugen::cluster {

std::string Layout::chunkName(uint32_t a, uint32_t b) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%06u-%06u", a, b);
  return buf;
}

std::vector<TakePlan> takesFromPlan(const nlohmann::json& plan) {
  std::vector<TakePlan> out;
  for (const auto& t : plan.at("takes")) {
    TakePlan p;
    p.name = t.at("name").get<std::string>();
    p.dir = t.at("dir").get<std::string>();
    p.frames = t.at("frames").get<uint32_t>();
    for (const auto& c : t.at("chunks")) p.chunks.emplace_back(c.at(0).get<uint32_t>(), c.at(1).get<uint32_t>());
    out.push_back(std::move(p));
  }
  return out;
}

int defaultFramesPerTask(uint32_t frames, size_t cameras) {
  const int target = std::max(1, static_cast<int>(1024 / std::max<size_t>(1, cameras)));
  const int tasks = std::max(1, static_cast<int>((frames + target - 1) / target));
  return static_cast<int>((frames + tasks - 1) / tasks);
}

namespace {

std::string absolutePath(const std::string& p) {
  std::string s = fs::absolute(p).lexically_normal().string();
  while (s.size() > 1 && s.back() == '/') s.pop_back();
  return s;
}

std::string selfBinary() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  MUGEN_CHECK(!ec, "/proc/self/exe", "cannot find this program's path: " << ec.message());
  return p.string();
}

bool fileSafe(const std::string& s) {
  return !s.empty() && s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789._-") ==
                           std::string::npos;
}

std::vector<TakePlan> planTakes(const SubmitOptions& opt) {
  MUGEN_CHECK(!opt.takes.empty(), "submit", "no takes given");
  MUGEN_CHECK(opt.frames_per_task >= 0, "--frames-per-task", "must not be negative");
  std::vector<TakePlan> plans;
  std::map<std::string, std::string> seen;
  for (const std::string& t : opt.takes) {
    const TakeReader take(t);
    TakePlan p;
    p.dir = absolutePath(t);
    p.name = fs::path(p.dir).filename().string();
    MUGEN_CHECK(fileSafe(p.name), t, "the take's folder name '" << p.name << "' names its clip and jobs: use letters, digits, '.', '_', '-'");
    MUGEN_CHECK(!seen.count(p.name), t, "a take named '" << p.name << "' was already given (" << seen[p.name] << "); clip names must differ");
    seen[p.name] = t;
    p.frames = take.frameCount();
    MUGEN_CHECK(p.frames > 0, t, "the take has no frames");
    const uint32_t per = opt.frames_per_task > 0 ? static_cast<uint32_t>(opt.frames_per_task)
                                                 : static_cast<uint32_t>(defaultFramesPerTask(p.frames, take.cameraCount()));
    for (uint32_t a = 0; a < p.frames; a += per) p.chunks.emplace_back(a, std::min(p.frames, a + per));
    plans.push_back(std::move(p));
  }
  return plans;
}

// The tail every batch script ends with: run the step; when it fails, leave a note for the
// follower (exit status, log, host), written under a temporary name and renamed.
std::string failNote(const std::string& failed_var, const std::string& log_var) {
  return "rc=$?\n"
         "if [ \"$rc\" -ne 0 ]; then\n"
         "  printf '{\"exit\": %d, \"log\": \"%s\", \"host\": \"%s\"}\\n' \"$rc\" \"$" + log_var +
         "\" \"$(hostname)\" > \"$" + failed_var + ".tmp.$$\" && mv \"$" + failed_var + ".tmp.$$\" \"$" + failed_var +
         "\"\n"
         "fi\n"
         "exit \"$rc\"\n";
}

std::string scriptHead(const std::string& what) {
  return "#!/bin/bash\n# " + what + "\n# Written by `mugen-preprocess submit` (docs/cluster.md).\nset -u\n";
}

// The link split into stages (link_split.h): one script per stage; match and build are array
// jobs whose task i is the stage's task i.
void writeStageScripts(const Layout& L, const std::vector<TakePlan>& takes, const nlohmann::json& plan) {
  const std::string bin = shellQuote(plan["binary"].get<std::string>());
  const nlohmann::json& split = plan["link"]["split"];
  for (const std::string stage : {"match", "plan", "build", "finish"}) {
    const bool array = stage == "match" || stage == "build";
    std::string k = scriptHead("Link stage '" + stage + "'" + (array ? ", array task i of it" : "") + " (docs/cluster.md).");
    const std::string prefix = L.root + "/logs/link-" + stage + "-";
    if (array) {
      k += "i=${SLURM_ARRAY_TASK_ID:?run this as a Slurm array task}\n";
      k += "log=" + shellQuote(prefix) + "\"${SLURM_ARRAY_JOB_ID}_${i}.log\"\n";
      k += "failed=" + shellQuote(L.root + "/status/link-" + stage + "-") + "\"$i.failed\"\n";
    } else {
      k += "log=" + shellQuote(prefix) + "\"${SLURM_JOB_ID}.log\"\n";
      k += "failed=" + shellQuote(L.stageFailed(stage, -1)) + "\n";
    }
    k += "rm -f \"$failed\"\n";
    k += bin + " link";
    for (const TakePlan& t : takes) k.append(1, ' ').append(shellQuote(L.clip(t.name)));
    for (const auto& a : plan["link"]["args"]) k.append(1, ' ').append(shellQuote(a.get<std::string>()));
    k += " --out " + shellQuote(L.graph()) + " --stage " + stage + " --parts " + shellQuote(L.linkParts()) +
         " --match-groups " + split["match_groups"].dump() + " --build-tasks " + split["build_tasks"].dump();
    if (array)
      k += " --task \"$i\" --report " + shellQuote(L.root + "/reports/link-" + stage + "-") + "\"$i.json\"\n";
    else
      k += " --report " + shellQuote(L.stageReport(stage, -1)) + "\n";
    k += failNote("failed", "log");
    writeFileAtomic(L.script("link-" + stage), k);
  }
}

void writeScripts(const Layout& L, const std::vector<TakePlan>& takes, const nlohmann::json& plan) {
  const std::string bin = shellQuote(plan["binary"].get<std::string>());
  std::string recon_opts;
  if (!plan["config"].get<std::string>().empty()) recon_opts += " --config " + shellQuote(plan["config"].get<std::string>());
  if (!plan["voxel_size"].is_null()) recon_opts += " --voxel-size " + plan["voxel_size"].dump();
  for (const TakePlan& t : takes) {
    std::string first = "FIRST=(", end = "END=(";
    for (const auto& [a, b] : t.chunks) {
      first += std::to_string(a) + " ";
      end += std::to_string(b) + " ";
    }
    first.back() = ')';
    end.back() = ')';
    const std::string chunk_dir = L.root + "/chunks/" + t.name, rep_dir = L.root + "/reports/" + t.name;
    std::string s = scriptHead("Reconstructs one chunk of take " + t.name + ": array task i does frames FIRST[i]:END[i].");
    s += first + "\n" + end + "\n";
    s += "i=${SLURM_ARRAY_TASK_ID:?run this as a Slurm array task}\n"
         "name=$(printf '%06d-%06d' \"${FIRST[$i]}\" \"${END[$i]}\")\n";
    s += "log=" + shellQuote(L.root + "/logs/reconstruct-" + t.name + "-") + "\"${SLURM_ARRAY_JOB_ID}_${i}.log\"\n";
    s += "failed=" + shellQuote(L.root + "/status/" + t.name + "/") + "\"$name.failed\"\n";
    s += "rm -f \"$failed\"\n";
    s += bin + " reconstruct " + shellQuote(t.dir) + " --frames \"${FIRST[$i]}:${END[$i]}\" --chunk --out " +
         shellQuote(chunk_dir + "/") + "\"$name.clip\" --threads \"${SLURM_CPUS_PER_TASK:-1}\" --report " +
         shellQuote(rep_dir + "/") + "\"$name.json\"" + recon_opts + "\n";
    s += failNote("failed", "log");
    writeFileAtomic(L.script("reconstruct", t.name), s);

    std::string m = scriptHead("Merges the chunks of take " + t.name + " into its clip.");
    m += "log=" + shellQuote(L.root + "/logs/merge-" + t.name + "-") + "\"${SLURM_JOB_ID}.log\"\n";
    m += "failed=" + shellQuote(L.mergeFailed(t.name)) + "\nrm -f \"$failed\"\n";
    m += bin + " merge";
    for (const auto& [a, b] : t.chunks) m.append(1, ' ').append(shellQuote(L.chunkClip(t.name, a, b)));
    m += " --out " + shellQuote(L.clip(t.name)) + " --report " + shellQuote(L.mergeReport(t.name)) + "\n";
    m += failNote("failed", "log");
    writeFileAtomic(L.script("merge", t.name), m);
  }
  if (plan["link"]["enabled"].get<bool>() && !plan["link"]["split"].is_null()) {
    writeStageScripts(L, takes, plan);
  } else if (plan["link"]["enabled"].get<bool>()) {
    std::string k = scriptHead("Links the merged clips into the motion graph.");
    k += "log=" + shellQuote(L.root + "/logs/link-") + "\"${SLURM_JOB_ID}.log\"\n";
    k += "failed=" + shellQuote(L.linkFailed()) + "\nrm -f \"$failed\"\n";
    k += bin + " link";
    for (const TakePlan& t : takes) k.append(1, ' ').append(shellQuote(L.clip(t.name)));
    for (const auto& a : plan["link"]["args"]) k.append(1, ' ').append(shellQuote(a.get<std::string>()));
    k += " --out " + shellQuote(L.graph()) + " --report " + shellQuote(L.linkReport()) + "\n";
    k += failNote("failed", "log");
    writeFileAtomic(L.script("link"), k);
  }
  for (const auto& f : fs::directory_iterator(L.root + "/slurm"))
    fs::permissions(f.path(), fs::perms::owner_exec | fs::perms::group_exec, fs::perm_options::add);
}

// Options every job gets: resources, then --sbatch-arg as given (later options win in sbatch).
std::vector<std::string> resourceArgs(const nlohmann::json& slurm, int cpus) {
  std::vector<std::string> a;
  for (const char* k : {"partition", "account", "time", "mem"})
    if (!slurm[k].get<std::string>().empty()) a.push_back("--" + std::string(k) + "=" + slurm[k].get<std::string>());
  a.push_back("--cpus-per-task=" + std::to_string(cpus));
  for (const auto& e : slurm["extra"]) a.push_back(e.get<std::string>());
  return a;
}

std::string arraySpec(const std::vector<int>& tasks) {
  std::string s;
  for (size_t i = 0; i < tasks.size();) {
    size_t j = i;
    while (j + 1 < tasks.size() && tasks[j + 1] == tasks[j] + 1) ++j;
    if (!s.empty()) s += ',';
    s += std::to_string(tasks[i]);
    if (j > i) s.append(1, '-').append(std::to_string(tasks[j]));
    i = j + 1;
  }
  return s;
}

// What one submission sends: per take the chunk indices and whether to merge; the link.
struct Work {
  std::map<std::string, std::vector<int>> chunks;
  std::set<std::string> merges;
  bool link = false;  // the link as one job, or (split) any of its stages below
  std::vector<int> link_match, link_build;  // a split link's array tasks to send
  bool link_plan = false, link_finish = false;
};

// Submits `work` (or prints it as a shell transcript with dry_run); returns the submission's
// record for jobs.json.
nlohmann::json sendWork(const Layout& L, const nlohmann::json& plan, const std::vector<TakePlan>& takes,
                        const Work& work, bool dry_run) {
  const nlohmann::json& slurm = plan["slurm"];
  const int cpus = slurm["cpus_per_task"].get<int>();
  const int link_cpus = slurm["link_cpus_per_task"].get<int>() > 0 ? slurm["link_cpus_per_task"].get<int>() : cpus;
  nlohmann::json jobs = nlohmann::json::array();
  std::vector<std::string> merge_ids;
  auto send = [&](const std::string& var, std::vector<std::string> args) {
    if (!dry_run) return sbatch(args);
    // Placeholders for earlier jobs' ids stay expandable: double quotes, not single.
    std::string line = "sbatch --parsable";
    for (const auto& a : args) {
      line += ' ';
      if (a.find('$') == std::string::npos)
        line += shellQuote(a);
      else
        line.append(1, '"').append(a).append(1, '"');
    }
    std::cout << var << "=$(" << line << ")\n";
    return "$" + var;
  };
  for (const TakePlan& t : takes) {
    std::string rec_id;
    const auto it = work.chunks.find(t.name);
    if (it != work.chunks.end() && !it->second.empty()) {
      auto args = resourceArgs(slurm, cpus);
      args.insert(args.begin(), {"--job-name=mugen-reconstruct-" + t.name, "--array=" + arraySpec(it->second),
                                 "--output=" + L.root + "/logs/reconstruct-" + t.name + "-%A_%a.log",
                                 "--chdir=" + L.root});
      args.push_back(L.script("reconstruct", t.name));
      rec_id = send("RECONSTRUCT_" + std::to_string(jobs.size()), args);
      jobs.push_back({{"kind", "reconstruct"}, {"take", t.name}, {"id", rec_id}, {"tasks", it->second}});
    }
    if (!work.merges.count(t.name)) continue;
    auto args = resourceArgs(slurm, 1);
    args.insert(args.begin(), {"--job-name=mugen-merge-" + t.name,
                               "--output=" + L.root + "/logs/merge-" + t.name + "-%j.log", "--chdir=" + L.root});
    if (!rec_id.empty()) args.insert(args.begin(), "--dependency=afterok:" + rec_id);
    args.push_back(L.script("merge", t.name));
    const std::string id = send("MERGE_" + std::to_string(jobs.size()), args);
    jobs.push_back({{"kind", "merge"}, {"take", t.name}, {"id", id}});
    merge_ids.push_back(id);
  }
  if (work.link && !plan["link"]["split"].is_null()) {
    // Each stage after the last stage sent (or the merges sent), with afterok.
    std::vector<std::string> deps = merge_ids;
    auto stage = [&](const std::string& name, const std::vector<int>* tasks) {
      auto args = resourceArgs(slurm, link_cpus);
      args.insert(args.begin(), {"--job-name=mugen-link-" + name,
                                 "--output=" + L.root + "/logs/link-" + name + (tasks ? "-%A_%a.log" : "-%j.log"),
                                 "--chdir=" + L.root});
      if (tasks) args.insert(args.begin() + 1, "--array=" + arraySpec(*tasks));
      if (!deps.empty()) {
        std::string dep = "--dependency=afterok";
        for (const auto& d : deps) dep += ":" + d;
        args.insert(args.begin(), dep);
      }
      args.push_back(L.script("link-" + name));
      std::string var = "LINK_" + name;
      for (char& c : var) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
      const std::string id = send(var, args);
      nlohmann::json j = {{"kind", "link-" + name}, {"id", id}};
      if (tasks) j["tasks"] = *tasks;
      jobs.push_back(j);
      deps = {id};
    };
    if (!work.link_match.empty()) stage("match", &work.link_match);
    if (work.link_plan) stage("plan", nullptr);
    if (!work.link_build.empty()) stage("build", &work.link_build);
    if (work.link_finish) stage("finish", nullptr);
  } else if (work.link) {
    auto args = resourceArgs(slurm, link_cpus);
    args.insert(args.begin(), {"--job-name=mugen-link", "--output=" + L.root + "/logs/link-%j.log", "--chdir=" + L.root});
    if (!merge_ids.empty()) {
      std::string dep = "--dependency=afterok";
      for (const auto& m : merge_ids) dep += ":" + m;
      args.insert(args.begin(), dep);
    }
    args.push_back(L.script("link"));
    jobs.push_back({{"kind", "link"}, {"id", send("LINK", args)}});
  }
  return {{"dry_run", dry_run}, {"jobs", jobs}};
}

// Whether and how the link is split into stages: with at least link_split_pairs ordered clip
// pairs, link_tasks build tasks (default one per ordered pair, at most 64) and the most clip
// groups whose match tasks are no more than the build tasks. null: one link job.
nlohmann::json linkSplit(const SubmitOptions& opt, size_t clips) {
  MUGEN_CHECK(opt.link_split_pairs >= 0, "--link-split-pairs", "must not be negative");
  MUGEN_CHECK(opt.link_tasks >= 0, "--link-tasks", "must not be negative");
  const int pairs = static_cast<int>(clips * clips);
  if (!opt.link || opt.link_split_pairs == 0 || pairs < opt.link_split_pairs) return nullptr;
  const int build = opt.link_tasks > 0 ? opt.link_tasks : std::min(pairs, 64);
  int groups = 1;
  while (groups < static_cast<int>(clips) && link::matchTaskCount(groups + 1) <= build) ++groups;
  return {{"match_groups", groups}, {"build_tasks", build}};
}

void recordSubmission(const Layout& L, const nlohmann::json& submission) {
  nlohmann::json all = fs::exists(L.jobs()) ? readJsonFile(L.jobs()) : nlohmann::json{{"submissions", nlohmann::json::array()}};
  all["submissions"].push_back(submission);
  writeJsonAtomic(L.jobs(), all);
}

size_t taskCount(const nlohmann::json& submission) {
  size_t n = 0;
  for (const auto& j : submission["jobs"]) n += j.contains("tasks") ? j["tasks"].size() : 1;
  return n;
}

// A split link's stages to send again: every task of every stage after a stage that runs again
// (or after a merge that does), and otherwise the tasks whose part is missing. Their earlier
// outputs and failure notes are removed, so that --wait sees only what the new tasks write.
nlohmann::json resumeLinkStages(const Layout& L, const nlohmann::json& split, bool merges_resent, bool dry_run, Work& work) {
  const int groups = split["match_groups"].get<int>(), builds = split["build_tasks"].get<int>();
  const std::string parts = L.linkParts();
  for (int k = 0; groups > 1 && k < link::matchTaskCount(groups); ++k)
    if (merges_resent || !fs::exists(link::matchPartPath(parts, k))) work.link_match.push_back(k);
  work.link_plan = merges_resent || !work.link_match.empty() || !fs::exists(link::planPath(parts));
  for (int k = 0; k < builds; ++k)
    if (work.link_plan || !fs::exists(link::buildPartPath(parts, k))) work.link_build.push_back(k);
  work.link_finish = work.link_plan || !work.link_build.empty() || !fs::exists(L.linkReport());
  work.link = !work.link_match.empty() || work.link_plan || !work.link_build.empty() || work.link_finish;
  if (!dry_run) {
    for (int k : work.link_match) {
      fs::remove(link::matchPartPath(parts, k));
      fs::remove(L.stageFailed("match", k));
    }
    if (work.link_plan) {
      fs::remove(link::planPath(parts));
      fs::remove(L.stageFailed("plan", -1));
    }
    for (int k : work.link_build) {
      fs::remove(link::buildPartPath(parts, k));
      fs::remove(L.stageFailed("build", k));
    }
    if (work.link_finish) {
      fs::remove(L.linkReport());
      fs::remove(L.linkFailed());
    }
  }
  return {{"match", work.link_match}, {"plan", work.link_plan}, {"build", work.link_build}, {"finish", work.link_finish}};
}

}  // namespace

nlohmann::json submit(const SubmitOptions& opt) {
  MUGEN_CHECK(!opt.out.empty(), "--out", "no output folder given");
  MUGEN_CHECK(opt.slurm.cpus_per_task > 0, "--cpus-per-task", "must be positive");
  Layout L{absolutePath(opt.out)};
  MUGEN_CHECK(!fs::exists(L.plan()), L.plan(),
              "the folder already holds a submission: send what is missing with `submit --resume " << L.root
                                                                                                << "`, or choose another --out");
  const std::vector<TakePlan> takes = planTakes(opt);
  if (!opt.config.empty()) MUGEN_CHECK(fs::is_regular_file(opt.config), opt.config, "no such config file");
  for (const char* d : {"slurm", "chunks", "clips", "logs", "status", "reports"}) fs::create_directories(L.root + "/" + d);
  for (const TakePlan& t : takes)
    for (const char* d : {"chunks", "status", "reports"}) fs::create_directories(L.root + "/" + d + "/" + t.name);

  nlohmann::json jtakes = nlohmann::json::array();
  for (const TakePlan& t : takes) {
    nlohmann::json chunks = nlohmann::json::array();
    for (const auto& [a, b] : t.chunks) chunks.push_back({a, b});
    jtakes.push_back({{"name", t.name}, {"dir", t.dir}, {"frames", t.frames}, {"chunks", chunks}});
  }
  nlohmann::json plan = {
      {"binary", opt.binary.empty() ? selfBinary() : absolutePath(opt.binary)},
      {"config", opt.config.empty() ? "" : absolutePath(opt.config)},
      {"voxel_size", opt.voxel_size ? nlohmann::json(*opt.voxel_size) : nlohmann::json()},
      {"frames_per_task", opt.frames_per_task},
      {"link", {{"enabled", opt.link}, {"args", opt.link_args}, {"split", linkSplit(opt, takes.size())}}},
      {"slurm",
       {{"partition", opt.slurm.partition}, {"account", opt.slurm.account}, {"time", opt.slurm.time},
        {"mem", opt.slurm.mem}, {"cpus_per_task", opt.slurm.cpus_per_task},
        {"link_cpus_per_task", opt.slurm.link_cpus_per_task}, {"extra", opt.slurm.extra}}},
      {"takes", jtakes}};
  writeScripts(L, takes, plan);

  Work work;
  for (const TakePlan& t : takes) {
    for (size_t i = 0; i < t.chunks.size(); ++i) work.chunks[t.name].push_back(static_cast<int>(i));
    work.merges.insert(t.name);
  }
  work.link = opt.link;
  if (opt.link && !plan["link"]["split"].is_null()) {
    const int groups = plan["link"]["split"]["match_groups"].get<int>();
    for (int k = 0; groups > 1 && k < link::matchTaskCount(groups); ++k) work.link_match.push_back(k);
    for (int k = 0; k < plan["link"]["split"]["build_tasks"].get<int>(); ++k) work.link_build.push_back(k);
    work.link_plan = work.link_finish = true;
  }
  const nlohmann::json submission = sendWork(L, plan, takes, work, opt.dry_run);
  if (opt.dry_run) {
    // A dry run leaves the scripts to read but no plan, so that a real submit may follow.
    return {{"command", "submit"}, {"dir", L.root}, {"dry_run", true}, {"plan", plan}, {"tasks", taskCount(submission)}};
  }
  writeJsonAtomic(L.plan(), plan);
  recordSubmission(L, submission);
  for (const auto& j : submission["jobs"])
    spdlog::info("submit: {} job {}{}", j["kind"].get<std::string>(), j["id"].get<std::string>(),
                 j.contains("take") ? " (take " + j["take"].get<std::string>() + ")" : "");
  return {{"command", "submit"}, {"dir", L.root}, {"dry_run", false}, {"submission", submission},
          {"tasks", taskCount(submission)}};
}

nlohmann::json resume(const std::string& dir, bool dry_run) {
  Layout L{absolutePath(dir)};
  MUGEN_CHECK(fs::is_regular_file(L.plan()), L.root, "no plan.json: not a folder `submit` wrote");
  const nlohmann::json plan = readJsonFile(L.plan());
  const std::vector<TakePlan> takes = takesFromPlan(plan);
  const nlohmann::json all = fs::exists(L.jobs()) ? readJsonFile(L.jobs()) : nlohmann::json{{"submissions", nlohmann::json::array()}};

  // Earlier jobs: refuse while a reconstruction task is queued or any task runs. Merges and
  // links still waiting are cancelled: they wait on a dependency that may never be met, and
  // resume sends again every merge and link whose output is missing.
  std::vector<std::string> ids, stale;
  std::set<std::string> waiting_kind;
  for (const auto& s : all["submissions"])
    for (const auto& j : s["jobs"]) {
      ids.push_back(j["id"].get<std::string>());
      if (j["kind"] != "reconstruct") waiting_kind.insert(j["id"].get<std::string>());
    }
  // A link stage's array tasks wait like a merge: stale once what they wait on failed.
  const auto job_of = [](const std::string& key) { return key.substr(0, key.find('_')); };
  const auto queue = squeue(ids);
  for (const auto& [id, e] : queue) {
    if (finalState(e.state)) continue;
    if (e.state == "PENDING" && waiting_kind.count(job_of(id))) {
      stale.push_back(id);
      continue;
    }
    throw Error(L.root, "task " + id + " of an earlier submission is still " + e.state +
                            ": wait for it to end, or scancel it, then resume");
  }
  if (!dry_run) scancel(stale);

  Work work;
  size_t chunks_done = 0;
  for (const TakePlan& t : takes) {
    for (size_t i = 0; i < t.chunks.size(); ++i) {
      const auto [a, b] = t.chunks[i];
      if (chunkDone(L.chunkClip(t.name, a, b))) {
        ++chunks_done;
        continue;
      }
      work.chunks[t.name].push_back(static_cast<int>(i));
      if (!dry_run) fs::remove(L.chunkFailed(t.name, a, b));
    }
    const bool merged = fs::exists(L.mergeReport(t.name)) && fs::exists(L.clip(t.name));
    if (work.chunks.count(t.name) || !merged) {
      work.merges.insert(t.name);
      if (!dry_run) {
        fs::remove(L.mergeReport(t.name));
        fs::remove(L.mergeFailed(t.name));
      }
    }
  }
  nlohmann::json link_resent;
  if (plan["link"]["enabled"].get<bool>() && !plan["link"]["split"].is_null()) {
    link_resent = resumeLinkStages(L, plan["link"]["split"], !work.merges.empty(), dry_run, work);
  } else {
    work.link = plan["link"]["enabled"].get<bool>() && (!work.merges.empty() || !fs::exists(L.linkReport()));
    if (work.link && !dry_run) {
      fs::remove(L.linkReport());
      fs::remove(L.linkFailed());
    }
  }
  nlohmann::json resent = nlohmann::json::object();
  size_t chunks_resent = 0;
  for (const auto& [take, tasks] : work.chunks) {
    resent[take] = tasks;
    chunks_resent += tasks.size();
  }
  nlohmann::json submission = sendWork(L, plan, takes, work, dry_run);
  if (!dry_run && !submission["jobs"].empty()) recordSubmission(L, submission);
  spdlog::info("resume: {} chunks done, {} sent again, {} merges, link {}; {} stale jobs cancelled", chunks_done,
               chunks_resent, work.merges.size(), work.link ? "yes" : "no", stale.size());
  return {{"command", "submit --resume"},
          {"dir", L.root},
          {"dry_run", dry_run},
          {"chunks_done", chunks_done},
          {"chunks_resubmitted", chunks_resent},
          {"chunks_resubmitted_by_take", resent},
          {"merges_resubmitted", work.merges.size()},
          {"link_resubmitted", work.link},
          {"link_tasks_resubmitted", link_resent},
          {"stale_jobs_cancelled", stale},
          {"submission", submission},
          {"tasks", taskCount(submission)}};
}

}  // namespace mugen::cluster
