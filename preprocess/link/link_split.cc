#include "preprocess/link/link_split.h"

#include <spdlog/spdlog.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <set>

#include "core/error.h"
#include "core/fileio.h"
#include "core/progress.h"
#include "core/report.h"
#include "preprocess/transition/transition_builder.h"

namespace fs = std::filesystem;

namespace mugen::link {

int matchTaskCount(int groups) { return groups * (groups + 1) / 2; }

std::pair<int, int> matchTaskGroups(int groups, int task) {
  MUGEN_CHECK(task >= 0 && task < matchTaskCount(groups), "link --task",
              "match task " << task << " is outside 0.." << matchTaskCount(groups) - 1 << " for " << groups << " groups");
  for (int g = 0; g < groups; ++g) {
    if (task < groups - g) return {g, g + task};
    task -= groups - g;
  }
  return {0, 0};
}

std::vector<std::pair<int, int>> clipGroups(int clips, int groups) {
  std::vector<std::pair<int, int>> out;
  for (int g = 0; g < groups; ++g) out.emplace_back(g * clips / groups, (g + 1) * clips / groups);
  return out;
}

std::string matchPartPath(const std::string& parts, int task) {
  return (fs::path(parts) / ("match-" + std::to_string(task) + ".bin")).string();
}
std::string planPath(const std::string& parts) { return (fs::path(parts) / "plan.json").string(); }
std::string buildPartPath(const std::string& parts, int task) {
  return (fs::path(parts) / ("build-" + std::to_string(task) + ".json")).string();
}

namespace {

constexpr char kMatchMagic[8] = {'M', 'U', 'G', 'L', 'M', 'A', 'T', '1'};

// A match part: the clip pairs one task kept, with the counts the report sums.
struct MatchPart {
  std::vector<std::string> names;  // every clip, in order
  int groups = 0, task = 0;
  uint64_t union_exact_pairs = 0;  // exact similarities over every pair the task searched
  double seconds[4] = {0, 0, 0, 0};
  std::vector<PairResult> pairs;   // clip indices global
  std::vector<std::vector<TransitionCandidate>> found;  // per pair, in the search's order
};

struct Writer {
  std::string s;
  template <class T>
  void put(const T& v) { s.append(reinterpret_cast<const char*>(&v), sizeof v); }
  template <class T>
  void vec(const std::vector<T>& v) {
    put(static_cast<uint64_t>(v.size()));
    s.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
  }
  void str(const std::string& v) {
    put(static_cast<uint64_t>(v.size()));
    s += v;
  }
};

struct Reader {
  const std::vector<uint8_t>& b;
  std::string path;
  size_t at = 0;
  void need(size_t n) {
    MUGEN_CHECK(n <= b.size() - at, path + " offset " + std::to_string(at), "the match part is cut short");
  }
  template <class T>
  T get() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, b.data() + at, sizeof v);
    at += sizeof v;
    return v;
  }
  template <class T>
  std::vector<T> vec(size_t expect) {
    const uint64_t n = get<uint64_t>();
    MUGEN_CHECK(n == expect, path + " offset " + std::to_string(at), "holds " << n << " values, not " << expect);
    need(n * sizeof(T));
    std::vector<T> v(n);
    if (n) std::memcpy(v.data(), b.data() + at, n * sizeof(T));
    at += n * sizeof(T);
    return v;
  }
  std::string str() {
    const uint64_t n = get<uint64_t>();
    need(n);
    std::string v(reinterpret_cast<const char*>(b.data() + at), n);
    at += n;
    return v;
  }
};

void writeMatchPart(const std::string& path, const MatchPart& m) {
  Writer w;
  w.s.append(kMatchMagic, sizeof kMatchMagic);
  w.put(static_cast<uint32_t>(m.names.size()));
  for (const auto& n : m.names) w.str(n);
  w.put(static_cast<int32_t>(m.groups));
  w.put(static_cast<int32_t>(m.task));
  w.put(m.union_exact_pairs);
  for (double s : m.seconds) w.put(s);
  w.put(static_cast<uint32_t>(m.pairs.size()));
  for (size_t k = 0; k < m.pairs.size(); ++k) {
    const PairResult& p = m.pairs[k];
    for (int v : {p.from_clip, p.to_clip, p.rows, p.cols, p.self_jump, p.transitionable_count})
      w.put(static_cast<int32_t>(v));
    w.vec(p.pair_cost);
    w.vec(p.window);
    w.vec(p.exact);
    w.vec(p.transitionable);
    w.put(static_cast<uint32_t>(m.found[k].size()));
    for (const TransitionCandidate& c : m.found[k]) {
      w.put(c.from_frame);
      w.put(c.to_frame);
      w.put(c.cost);
      w.put(static_cast<uint8_t>(c.match.matched));
      w.put(c.match.cost);
      w.put(static_cast<int32_t>(c.match.points));
      w.put(c.match.yaw);
      for (int i = 0; i < 3; ++i) w.put(c.match.translation[i]);
    }
  }
  w.put(crc32(w.s.data(), w.s.size()));  // a part damaged on the shared filesystem is refused
  writeFileAtomic(path, w.s);
}

MatchPart readMatchPart(const std::string& path) {
  MUGEN_CHECK(fs::is_regular_file(path), path, "the match part is missing: its match task has not run or failed");
  const std::vector<uint8_t> bytes = readFileBytes(path);
  MUGEN_CHECK(bytes.size() >= sizeof kMatchMagic + sizeof(uint32_t), path, "the match part is cut short");
  uint32_t crc = 0;
  std::memcpy(&crc, bytes.data() + bytes.size() - sizeof crc, sizeof crc);
  MUGEN_CHECK(crc == crc32(bytes.data(), bytes.size() - sizeof crc), path,
              "the match part is damaged or cut short (its CRC-32 does not match)");
  Reader r{bytes, path};
  r.need(sizeof kMatchMagic);
  MUGEN_CHECK(std::memcmp(bytes.data(), kMatchMagic, sizeof kMatchMagic) == 0, path, "is not a link match part");
  r.at = sizeof kMatchMagic;
  MatchPart m;
  m.names.resize(r.get<uint32_t>());
  for (auto& n : m.names) n = r.str();
  m.groups = r.get<int32_t>();
  m.task = r.get<int32_t>();
  m.union_exact_pairs = r.get<uint64_t>();
  for (double& s : m.seconds) s = r.get<double>();
  const uint32_t np = r.get<uint32_t>();
  for (uint32_t k = 0; k < np; ++k) {
    PairResult p;
    p.from_clip = r.get<int32_t>();
    p.to_clip = r.get<int32_t>();
    p.rows = r.get<int32_t>();
    p.cols = r.get<int32_t>();
    p.self_jump = r.get<int32_t>();
    p.transitionable_count = r.get<int32_t>();
    MUGEN_CHECK(p.rows >= 0 && p.cols >= 0, path, "pair " << k << " has a negative size");
    const size_t n = static_cast<size_t>(p.rows) * p.cols;
    p.pair_cost = r.vec<float>(n);
    p.window = r.vec<float>(n);
    p.exact = r.vec<uint8_t>(n);
    p.transitionable = r.vec<uint8_t>(p.rows);
    std::vector<TransitionCandidate> found(r.get<uint32_t>());
    for (TransitionCandidate& c : found) {
      c.from_clip = p.from_clip;
      c.to_clip = p.to_clip;
      c.from_frame = r.get<uint32_t>();
      c.to_frame = r.get<uint32_t>();
      c.cost = r.get<double>();
      c.match.matched = r.get<uint8_t>() != 0;
      c.match.cost = r.get<double>();
      c.match.points = r.get<int32_t>();
      c.match.yaw = r.get<double>();
      for (int i = 0; i < 3; ++i) c.match.translation[i] = r.get<double>();
    }
    m.pairs.push_back(std::move(p));
    m.found.push_back(std::move(found));
  }
  MUGEN_CHECK(r.at + sizeof crc == bytes.size(), path, "has " << bytes.size() - sizeof crc - r.at << " bytes after its last pair");
  return m;
}

int arrayTask(const SplitOptions& split) {
  if (split.task >= 0) return split.task;
  const char* id = std::getenv("SLURM_ARRAY_TASK_ID");
  MUGEN_CHECK(id && *id, "link --task", "no task given and SLURM_ARRAY_TASK_ID is not set");
  return std::atoi(id);
}

std::vector<std::string> clipNames(const std::vector<ClipSkeletons>& clips) {
  std::vector<std::string> names;
  for (const auto& c : clips) names.push_back(c.name);
  return names;
}

// Match task k: the clips of groups g and h searched together; the pairs between g and h kept.
nlohmann::json runMatchTask(const LinkOptions& opt, const SplitOptions& split) {
  Stopwatch sw;
  const std::vector<ClipSkeletons> clips = readLinkClips(opt);
  const int C = static_cast<int>(clips.size());
  MUGEN_CHECK(split.match_groups >= 1 && split.match_groups <= C, "link --match-groups",
              "must be 1.." << C << " (the clips), not " << split.match_groups);
  const int task = arrayTask(split);
  const auto [g, h] = matchTaskGroups(split.match_groups, task);
  const auto groups = clipGroups(C, split.match_groups);
  std::vector<int> global;  // the searched clips' indices
  for (int c = groups[g].first; c < groups[g].second; ++c) global.push_back(c);
  if (h != g)
    for (int c = groups[h].first; c < groups[h].second; ++c) global.push_back(c);
  std::vector<ClipSkeletons> subset;
  for (int c : global) subset.push_back(clips[c]);
  SearchResult res;
  {
    Progress progress("link: matching skeletons", searchWorkUnits(subset));
    res = searchTransitions(subset, opt.search, [&](size_t n) { progress.tick(n); });
  }
  const auto inGroup = [&](int c, int grp) { return c >= groups[grp].first && c < groups[grp].second; };
  MatchPart m;
  m.names = clipNames(clips);
  m.groups = split.match_groups;
  m.task = task;
  m.union_exact_pairs = res.stats.exact_pairs;
  m.seconds[0] = res.stats.seconds_prepare;
  m.seconds[1] = res.stats.seconds_bound;
  m.seconds[2] = res.stats.seconds_exact;
  m.seconds[3] = res.stats.seconds_select;
  for (PairResult& p : res.pairs) {
    const int a = global[p.from_clip], b = global[p.to_clip];
    const bool keep = g == h || (inGroup(a, g) && inGroup(b, h)) || (inGroup(a, h) && inGroup(b, g));
    if (!keep) continue;
    std::vector<TransitionCandidate> found;
    for (int t : p.transitions) {
      TransitionCandidate c = res.transitions[t];
      c.from_clip = a;
      c.to_clip = b;
      found.push_back(c);
    }
    p.from_clip = a;
    p.to_clip = b;
    p.transitions.clear();
    m.pairs.push_back(std::move(p));
    m.found.push_back(std::move(found));
  }
  fs::create_directories(split.parts);
  writeMatchPart(matchPartPath(split.parts, task), m);
  spdlog::info("link match task {}: groups {} and {}, {} clips searched, {} clip pairs kept", task, g, h,
               subset.size(), m.pairs.size());
  return {{"stage", "match"}, {"task", task}, {"groups", {g, h}}, {"clips_searched", subset.size()},
          {"pairs", m.pairs.size()}, {"exact_pairs", res.stats.exact_pairs}, {"seconds", sw.seconds()}};
}

// Every match part joined into the search result one search over all clips gives.
SearchResult gatherMatchParts(const SplitOptions& split, const std::vector<ClipSkeletons>& clips) {
  const int C = static_cast<int>(clips.size()), G = split.match_groups;
  SearchResult res;
  res.clip_count = C;
  res.pairs.resize(static_cast<size_t>(C) * C);
  std::vector<std::vector<TransitionCandidate>> found(res.pairs.size());
  std::vector<char> seen(res.pairs.size(), 0);
  std::vector<uint64_t> exact(matchTaskCount(G));
  for (int k = 0; k < matchTaskCount(G); ++k) {
    const std::string path = matchPartPath(split.parts, k);
    MatchPart m = readMatchPart(path);
    MUGEN_CHECK(m.names == clipNames(clips) && m.groups == G && m.task == k, path,
                "was matched for other clips or another split (task " << m.task << " of " << m.groups << " groups)");
    exact[k] = m.union_exact_pairs;
    res.stats.seconds_prepare += m.seconds[0];
    res.stats.seconds_bound += m.seconds[1];
    res.stats.seconds_exact += m.seconds[2];
    res.stats.seconds_select += m.seconds[3];
    for (size_t i = 0; i < m.pairs.size(); ++i) {
      PairResult& p = m.pairs[i];
      MUGEN_CHECK(p.from_clip >= 0 && p.from_clip < C && p.to_clip >= 0 && p.to_clip < C, path, "names a clip pair out of range");
      MUGEN_CHECK(p.rows == static_cast<int>(clips[p.from_clip].frames.size()) &&
                      p.cols == static_cast<int>(clips[p.to_clip].frames.size()),
                  path, "the pair " << clips[p.from_clip].name << " -> " << clips[p.to_clip].name << " has other frame counts than the clips");
      const size_t pi = static_cast<size_t>(p.from_clip) * C + p.to_clip;
      MUGEN_CHECK(!seen[pi], path, "the pair " << clips[p.from_clip].name << " -> " << clips[p.to_clip].name << " is in two parts");
      seen[pi] = 1;
      found[pi] = std::move(m.found[i]);
      res.pairs[pi] = std::move(p);
    }
  }
  MUGEN_CHECK(std::count(seen.begin(), seen.end(), 1) == static_cast<long>(seen.size()), split.parts,
              "the match parts do not cover every clip pair");
  // Transitions in the order one search lists them: pair by pair, each pair's as found.
  for (size_t pi = 0; pi < res.pairs.size(); ++pi)
    for (auto& t : found[pi]) {
      res.pairs[pi].transitions.push_back(static_cast<int>(res.transitions.size()));
      res.transitions.push_back(std::move(t));
    }
  // The counts one search reports. Exact similarities per pair are not kept, but every pair is
  // searched alike whatever else is searched with it: a task (g, h) counted g's pairs, h's and
  // those between, and the tasks (g, g), (h, h) the first two.
  for (const auto& c : clips) res.stats.frames += c.frames.size();
  for (const PairResult& p : res.pairs)
    for (size_t k = 0; k < p.window.size(); ++k) {
      ++res.stats.frame_pairs;
      res.stats.matchable_pairs += std::isfinite(p.pair_cost[k]) ? 1 : 0;
      res.stats.windows += std::isfinite(p.window[k]) ? 1 : 0;
      res.stats.windows_by_bound += std::isfinite(p.window[k]) && !p.exact[k] ? 1 : 0;
    }
  std::vector<uint64_t> diagonal(G);
  for (int k = 0; k < matchTaskCount(G); ++k) {
    const auto [g, h] = matchTaskGroups(G, k);
    if (g == h) diagonal[g] = exact[k];
  }
  for (int k = 0; k < matchTaskCount(G); ++k) {
    const auto [g, h] = matchTaskGroups(G, k);
    res.stats.exact_pairs += g == h ? exact[k] : exact[k] - diagonal[g] - diagonal[h];
  }
  return res;
}

nlohmann::json graphToJson(const MotionGraph& g) {
  nlohmann::json clips = nlohmann::json::array(), transitions = nlohmann::json::array();
  for (const auto& c : g.clips) clips.push_back({{"name", c.name}, {"file", c.file}, {"frames", c.frames}, {"fps", c.fps}});
  for (const auto& t : g.transitions)
    transitions.push_back({{"from_clip", t.from_clip}, {"from_frame", t.from_frame}, {"to_clip", t.to_clip},
                           {"to_frame", t.to_frame}, {"cost", t.cost},
                           {"translation", {t.translation.x(), t.translation.y(), t.translation.z()}},
                           {"yaw", t.yaw}, {"length", t.length}});
  return {{"clips", clips}, {"transitions", transitions}};
}

MotionGraph graphFromJson(const nlohmann::json& j, const std::string& where) {
  MotionGraph g;
  try {
    for (const auto& c : j.at("clips"))
      g.clips.push_back({c.at("name").get<std::string>(), c.at("file").get<std::string>(), c.at("frames").get<uint32_t>(),
                         c.at("fps").get<double>()});
    for (const auto& jt : j.at("transitions")) {
      Transition t;
      t.from_clip = jt.at("from_clip").get<int>();
      t.from_frame = jt.at("from_frame").get<uint32_t>();
      t.to_clip = jt.at("to_clip").get<int>();
      t.to_frame = jt.at("to_frame").get<uint32_t>();
      t.cost = jt.at("cost").get<double>();
      for (int k = 0; k < 3; ++k) t.translation[k] = jt.at("translation").at(k).get<double>();
      t.yaw = jt.at("yaw").get<double>();
      t.length = jt.at("length").get<uint32_t>();
      MUGEN_CHECK(t.from_clip >= 0 && t.from_clip < static_cast<int>(g.clips.size()) && t.to_clip >= 0 &&
                      t.to_clip < static_cast<int>(g.clips.size()),
                  where, "a transition names a clip out of range");
      g.transitions.push_back(t);
    }
  } catch (const nlohmann::json::exception& e) {
    throw Error(where, std::string("the link plan is malformed: ") + e.what());
  }
  return g;
}

nlohmann::json readPlan(const SplitOptions& split) {
  const std::string path = planPath(split.parts);
  MUGEN_CHECK(fs::is_regular_file(path), path, "the link plan is missing: the plan stage has not run or failed");
  return readJsonFile(path);
}

nlohmann::json runPlanStage(const LinkOptions& opt, const SplitOptions& split, bool cuts) {
  Stopwatch sw;
  SearchFn search;
  if (split.match_groups > 1) search = [&](const std::vector<ClipSkeletons>& clips) { return gatherMatchParts(split, clips); };
  LinkPlan plan = planLink(opt, cuts, search);
  fs::create_directories(split.parts);
  writeJsonAtomic(planPath(split.parts),
                  {{"format", "mugen-link-plan"}, {"clips", opt.clips}, {"cuts", cuts},
                   {"graph", graphToJson(plan.graph)}, {"report", plan.report}});
  spdlog::info("link plan: {} transitions to build", plan.graph.transitions.size());
  return {{"stage", "plan"}, {"transitions", plan.graph.transitions.size()}, {"seconds", sw.seconds()}};
}

nlohmann::json runBuildTask(const LinkOptions& opt, const SplitOptions& split,
                            const transition::BuilderOptions& options) {
  Stopwatch sw;
  const int task = arrayTask(split);
  MUGEN_CHECK(split.build_tasks >= 1 && task < split.build_tasks, "link --task",
              "build task " << task << " is outside 0.." << split.build_tasks - 1);
  const nlohmann::json plan = readPlan(split);
  MotionGraph graph = graphFromJson(plan.at("graph"), planPath(split.parts));
  nlohmann::json built = nlohmann::json::array(), report;
  if (!plan.at("cuts").get<bool>()) {
    transition::TransitionClipBuilder builder(opt.out, options);
    size_t mine = 0;
    for (size_t t = task; t < graph.transitions.size(); t += split.build_tasks) ++mine;
    Progress progress("link: building transition clips", mine);
    for (size_t t = task; t < graph.transitions.size(); t += split.build_tasks) {
      builder.build(graph, t, graph.transitions[t]);
      built.push_back({{"index", t}, {"clip_file", graph.transitions[t].clip_file}, {"length", graph.transitions[t].length}});
      progress.tick();
    }
    report = builder.report();
  }
  fs::create_directories(split.parts);
  writeJsonAtomic(buildPartPath(split.parts, task),
                  {{"task", task}, {"tasks", split.build_tasks}, {"transitions", built}, {"report", report}});
  return {{"stage", "build"}, {"task", task}, {"transitions", built.size()}, {"seconds", sw.seconds()}};
}

// The builders' reports of every build task as the one builder of a whole link reports them.
nlohmann::json sumBuildReports(const std::vector<nlohmann::json>& reports) {
  uint64_t clips = 0, frames = 0, bytes = 0, unfacing = 0;
  uint32_t least = 0, most = 0;
  double seconds = 0;
  for (const auto& r : reports) {
    if (r.is_null() || r.at("transition_clips").get<uint64_t>() == 0) continue;
    const uint32_t l = r.at("frames_per_transition_least").get<uint32_t>();
    least = clips ? std::min(least, l) : l;
    most = std::max(most, r.at("frames_per_transition_most").get<uint32_t>());
    clips += r.at("transition_clips").get<uint64_t>();
    frames += r.at("frames").get<uint64_t>();
    bytes += r.at("clip_bytes").get<uint64_t>();
    unfacing += r.at("vertices_without_facing_point").get<uint64_t>();
    seconds += r.at("seconds").get<double>();
  }
  return {{"transition_clips", clips}, {"frames", frames}, {"frames_per_transition_least", least},
          {"frames_per_transition_most", most},
          {"frames_per_transition_mean", clips ? static_cast<double>(frames) / clips : 0.0},
          {"clip_bytes", bytes}, {"vertices_without_facing_point", unfacing}, {"seconds", seconds}};
}

nlohmann::json runFinishStage(const LinkOptions& opt, const SplitOptions& split) {
  Stopwatch sw;
  const nlohmann::json plan = readPlan(split);
  LinkPlan lp;
  lp.graph = graphFromJson(plan.at("graph"), planPath(split.parts));
  lp.report = plan.at("report");
  const bool cuts = plan.at("cuts").get<bool>();
  std::vector<nlohmann::json> reports;
  std::set<size_t> filled;
  for (int k = 0; k < split.build_tasks; ++k) {
    const std::string path = buildPartPath(split.parts, k);
    MUGEN_CHECK(fs::is_regular_file(path), path, "the build part is missing: build task " << k << " has not run or failed");
    const nlohmann::json part = readJsonFile(path);
    MUGEN_CHECK(part.at("tasks").get<int>() == split.build_tasks && part.at("task").get<int>() == k, path,
                "was built as task " << part.at("task") << " of " << part.at("tasks") << ", not " << k << " of "
                                     << split.build_tasks);
    for (const auto& b : part.at("transitions")) {
      const size_t t = b.at("index").get<size_t>();
      MUGEN_CHECK(t < lp.graph.transitions.size() && t % split.build_tasks == static_cast<size_t>(k) && filled.insert(t).second,
                  path, "transition " << t << " does not belong to this task");
      lp.graph.transitions[t].clip_file = b.at("clip_file").get<std::string>();
      lp.graph.transitions[t].length = b.at("length").get<uint32_t>();
    }
    reports.push_back(part.at("report"));
  }
  if (!cuts)
    MUGEN_CHECK(filled.size() == lp.graph.transitions.size(), split.parts,
                filled.size() << " of the plan's " << lp.graph.transitions.size() << " transition clips were built");
  nlohmann::json report = finishLink(opt, std::move(lp), sw.seconds());
  report["split"] = {{"match_tasks", split.match_groups > 1 ? matchTaskCount(split.match_groups) : 0},
                     {"build_tasks", split.build_tasks}};
  if (!cuts) report["transition_clips"] = sumBuildReports(reports);
  writeReport(opt.report, report);
  return report;
}

}  // namespace

nlohmann::json runLinkStage(const LinkOptions& opt, const SplitOptions& split, bool cuts,
                            const transition::BuilderOptions& builder) {
  MUGEN_CHECK(!split.parts.empty(), "link --parts", "a link stage needs the folder of the partial results");
  MUGEN_CHECK(split.match_groups >= 1, "link --match-groups", "must be at least 1, not " << split.match_groups);
  MUGEN_CHECK(split.build_tasks >= 1, "link --build-tasks", "must be at least 1, not " << split.build_tasks);
  if (split.stage == "match") return runMatchTask(opt, split);
  if (split.stage == "plan") return runPlanStage(opt, split, cuts);
  if (split.stage == "build") return runBuildTask(opt, split, builder);
  if (split.stage == "finish") return runFinishStage(opt, split);
  throw Error("link --stage", "'" + split.stage + "' is not a stage: match, plan, build or finish");
}

}  // namespace mugen::link
