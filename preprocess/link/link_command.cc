#include "preprocess/link/link_command.h"
#include "preprocess/link/link_split.h"
#include "preprocess/transition/transition_builder.h"

#include <spdlog/spdlog.h>
#include <tbb/parallel_for.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <numbers>
#include <sstream>
#include <tuple>

#include "core/cli.h"
#include "core/clip.h"
#include "core/error.h"
#include "core/fileio.h"
#include "core/graph.h"
#include "core/progress.h"
#include "core/report.h"
#include "preprocess/link/heatmap.h"

namespace fs = std::filesystem;

namespace mugen::link {

namespace {

std::string fileSafe(const std::string& s) {
  std::string o;
  for (char c : s) o += (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_') ? c : '_';
  return o.empty() ? "clip" : o;
}

double round3(double v) { return std::round(v * 1000) / 1000; }

// A further exit is admitted only if its yaw agrees, within 20 degrees up to a half turn (front
// and back are settled later), with how the two clips face each other by their transitions (the
// axial mean of their yaws, B -> A counted as the turn back). A frame pair away from the local
// minima can match best at an unrelated turn; the takes' facing does not change between frames.
bool agreesWithPairFacing(const TransitionCandidate& c, const std::vector<TransitionCandidate>& transitions) {
  const int lo = std::min(c.from_clip, c.to_clip), hi = std::max(c.from_clip, c.to_clip);
  double cx = 0, cy = 0;
  for (const auto& t : transitions) {
    if (std::min(t.from_clip, t.to_clip) != lo || std::max(t.from_clip, t.to_clip) != hi) continue;
    const double r = t.from_clip == lo ? t.match.yaw : -t.match.yaw;
    cx += std::cos(2 * r);
    cy += std::sin(2 * r);
  }
  if (std::hypot(cx, cy) <= 1e-9) return false;
  const double facing = 0.5 * std::atan2(cy, cx);
  const double r = c.from_clip == lo ? c.match.yaw : -c.match.yaw;
  return std::abs(0.5 * std::remainder(2 * (r - facing), 2 * std::numbers::pi)) <= 20 * std::numbers::pi / 180;
}

// Each candidate's in-between frames at its search alignment (the final alignment, once front
// and back are settled, sets the length that is built).
std::vector<uint32_t> plannedLengths(const std::vector<ClipSkeletons>& clips,
                                     const std::vector<TransitionCandidate>& candidates, double speed,
                                     const PacingOptions& pacing) {
  std::vector<uint32_t> out(candidates.size());
  tbb::parallel_for(size_t{0}, candidates.size(), [&](size_t i) {
    const TransitionCandidate& c = candidates[i];
    const Eigen::Vector3d tr(c.match.translation.x(), c.match.translation.y(), 0.0);
    const double travel = poseTravel(clips[c.from_clip].frames[c.from_frame], clips[c.to_clip].frames[c.to_frame],
                                     c.match.yaw, tr, pacing.sample_rate);
    out[i] = static_cast<uint32_t>(transitionFrames(travel, speed, pacing));
  });
  return out;
}

// Summary of the front/back decisions: how many were decided by the surfaces, how many turned
// the search's alignment half round, the smallest margin, the largest turn.
nlohmann::json facingSummary(const nlohmann::json& facing, const MotionGraph& graph) {
  size_t by_surface = 0, by_pair = 0;
  double least_margin = 1e9, largest_turn = 0;
  for (const auto& f : facing) {
    if (!f.contains("yaw_deg")) continue;
    by_surface += f["decided_by"] == "surfaces";
    by_pair += f["decided_by"] == "clip pair";
    if (f["decided_by"] != "clip pair" && f.contains("margin_m"))
      least_margin = std::min(least_margin, f["margin_m"].get<double>());
  }
  for (const auto& t : graph.transitions)
    largest_turn = std::max(largest_turn, std::abs(t.yaw) * 180 / std::numbers::pi);
  return {{"decided_by_surfaces", by_surface},
          {"overruled_by_clip_pair", by_pair},
          {"least_margin_m", facing.empty() ? 0.0 : least_margin},
          {"largest_turn_deg", round3(largest_turn)},
          {"transitions", facing}};
}

}  // namespace

nlohmann::json transitionTable(const SearchResult& r, const std::vector<std::string>& names) {
  nlohmann::json rows = nlohmann::json::array(), self = nlohmann::json::array();
  double sum_frames = 0, sum_percent = 0;
  int n = 0;
  for (int a = 0; a < r.clip_count; ++a)
    for (int b = 0; b < r.clip_count; ++b) {
      const PairResult& p = r.pair(a, b);
      const double percent = p.rows ? 100.0 * p.transitionable_count / p.rows : 0;
      nlohmann::json row = {{"from", names[a]}, {"to", names[b]}, {"transitionable", p.transitionable_count},
                            {"frames", p.rows}, {"percent", round3(percent)},
                            {"transitions", p.transitions.size()}};
      if (a == b) {
        self.push_back(row);
        continue;
      }
      rows.push_back(row);
      sum_frames += p.transitionable_count;
      sum_percent += percent;
      ++n;
    }
  nlohmann::json t = {{"pairs", rows}, {"self", self}};
  t["mean_transitionable"] = n ? round3(sum_frames / n) : 0.0;
  t["mean_percent"] = n ? round3(sum_percent / n) : 0.0;
  t["ordered_pairs"] = n;
  return t;
}

std::string transitionTableMarkdown(const nlohmann::json& t) {
  std::ostringstream o;
  o << "# Transitionable frames\n\n"
    << "Frames of the source from which some frame of the target can be joined under the threshold "
       "(the reference method's Table 1).\n\n"
    << "| from | to | transitionable / frames | % | transitions |\n|---|---|---|---|---|\n";
  const auto row = [&](const nlohmann::json& r) {
    char pct[32];
    std::snprintf(pct, sizeof pct, "%.1f", r["percent"].get<double>());
    o << "| " << r["from"].get<std::string>() << " | " << r["to"].get<std::string>() << " | "
      << r["transitionable"].get<int>() << " / " << r["frames"].get<int>() << " | " << pct << " | "
      << r["transitions"].get<size_t>() << " |\n";
  };
  for (const auto& r : t["pairs"]) row(r);
  char mean[64];
  std::snprintf(mean, sizeof mean, "%.1f", t["mean_percent"].get<double>());
  o << "| **mean over " << t["ordered_pairs"].get<int>() << " ordered pairs of different clips** | | "
    << t["mean_transitionable"].get<double>() << " | " << mean << " | |\n";
  if (!t["self"].empty()) {
    o << "\nA clip joined to itself (further than the window from its own frame):\n\n"
      << "| clip | transitionable / frames | % | transitions |\n|---|---|---|---|\n";
    for (const auto& r : t["self"]) {
      char pct[32];
      std::snprintf(pct, sizeof pct, "%.1f", r["percent"].get<double>());
      o << "| " << r["from"].get<std::string>() << " | " << r["transitionable"].get<int>() << " / "
        << r["frames"].get<int>() << " | " << pct << " | " << r["transitions"].get<size_t>() << " |\n";
    }
  }
  return o.str();
}

namespace {

// Step 1: every clip's skeletons, and the graph's view of the clips.
struct LinkInput {
  std::vector<ClipSkeletons> clips;
  std::vector<GraphClip> graph_clips;
  size_t invalid = 0;  // skeletons that failed in reconstruction
};

LinkInput readClips(const LinkOptions& opt) {
  LinkInput in;
  std::map<std::string, std::string> seen;
  for (const std::string& path : opt.clips) {
    MUGEN_CHECK(fs::is_regular_file(path), path, "no such clip file");
    const ClipReader reader(path);
    ClipSkeletons c;
    c.name = reader.info().name.empty() ? fs::path(path).stem().string() : reader.info().name;
    MUGEN_CHECK(!seen.count(c.name), path,
                "a clip named '" << c.name << "' was already given (" << seen[c.name] << "); clip names must differ");
    seen[c.name] = path;
    MUGEN_CHECK(reader.frameCount() > 0, path, "the clip has no frames");
    c.frames.resize(reader.frameCount());
    tbb::parallel_for(uint32_t{0}, reader.frameCount(), [&](uint32_t f) { c.frames[f] = reader.readSkeleton(f); });
    for (const auto& s : c.frames) in.invalid += s.valid ? 0 : 1;
    c.fps = reader.info().fps;
    GraphClip g;
    g.name = c.name;
    g.frames = reader.frameCount();
    g.fps = reader.info().fps;
    in.graph_clips.push_back(g);
    in.clips.push_back(std::move(c));
  }
  return in;
}

}  // namespace

std::vector<ClipSkeletons> readLinkClips(const LinkOptions& opt) { return readClips(opt).clips; }

namespace {

// Step 3: the cheapest transitions of each clip pair, then exits where a visitor would wait too
// long (each source frame's cheapest window toward each clip), in the search's order.
struct Selection {
  std::vector<TransitionCandidate> selected;
  double speed = 0;  // the clips' 99th-percentile skeleton-point speed (pacing's yardstick)
  size_t kept_cheapest = 0;
  ExitDensityResult density;
  double seconds_pace = 0, seconds_density = 0;
};

Selection selectTransitions(const LinkOptions& opt, const SearchResult& result, const LinkInput& in) {
  Selection s;
  Stopwatch sw_pace;
  s.speed = clipPointSpeedQuantile(in.clips, 0.99, opt.pacing.sample_rate);
  std::vector<TransitionCandidate> candidates = result.transitions;
  if (opt.max_wait_s > 0)
    for (auto& c : rowMinima(result, in.clips, opt.search))
      if (agreesWithPairFacing(c, result.transitions)) candidates.push_back(std::move(c));
  const std::vector<uint32_t> planned = plannedLengths(in.clips, candidates, s.speed, opt.pacing);
  s.seconds_pace = sw_pace.seconds();
  Stopwatch sw_density;
  std::vector<char> keep = selectTransitionMask(result.transitions, opt.selection);
  s.kept_cheapest = std::count(keep.begin(), keep.end(), 1);
  keep.resize(candidates.size(), 0);
  if (opt.max_wait_s > 0) s.density = densifyExits(in.graph_clips, candidates, planned, opt.max_wait_s, &keep);
  for (size_t i = 0; i < keep.size(); ++i)
    if (keep[i]) s.selected.push_back(candidates[i]);
  std::stable_sort(s.selected.begin(), s.selected.end(), [](const TransitionCandidate& a, const TransitionCandidate& b) {
    return std::tie(a.from_clip, a.to_clip, a.from_frame, a.to_frame) <
           std::tie(b.from_clip, b.to_clip, b.from_frame, b.to_frame);
  });
  s.seconds_density = sw_density.seconds();
  spdlog::info("link: {} of the {} transitions kept ({} the cheapest per clip pair, {} more for waits under {} s)",
               s.selected.size(), result.transitions.size(), s.kept_cheapest, s.density.added, opt.max_wait_s);
  return s;
}

// Step 4: the transitions the facing check dropped leave the graph; returns how many.
size_t dropWrongFacing(MotionGraph& graph, const nlohmann::json& facing) {
  std::vector<Transition> kept;
  for (size_t t = 0; t < graph.transitions.size(); ++t)
    if (!facing[t].contains("dropped")) kept.push_back(graph.transitions[t]);
  const size_t dropped = graph.transitions.size() - kept.size();
  if (dropped) {
    graph.transitions = std::move(kept);
    pruneToLargestScc(graph);
    MUGEN_CHECK(!graph.clips.empty(), "link", "no transitions are left once those facing the wrong way are dropped");
  }
  return dropped;
}

// Step 6: the transitionable-frame table and the cost heatmaps; returns the files written.
std::vector<std::string> writeTables(const LinkOptions& opt, const fs::path& out, const SearchResult& result,
                                     const std::vector<std::string>& names, const nlohmann::json& table) {
  writeJsonAtomic((out / "transitionable.json").string(), table);
  writeFileAtomic((out / "transitionable.md").string(), transitionTableMarkdown(table));
  std::vector<std::string> written = {"graph.json", "transitionable.json", "transitionable.md"};
  if (!opt.heatmaps) return written;
  std::error_code ec;
  fs::create_directories(out / "heatmaps", ec);
  MUGEN_CHECK(fs::is_directory(out / "heatmaps"), (out / "heatmaps").string(), "cannot create the folder");
  for (int a = 0; a < result.clip_count; ++a)
    for (int b = 0; b < result.clip_count; ++b) {
      char prefix[32];
      std::snprintf(prefix, sizeof prefix, "%02d_", a);
      std::string name = "heatmaps/" + std::string(prefix) + fileSafe(names[a]) + "__";
      std::snprintf(prefix, sizeof prefix, "%02d_", b);
      name += std::string(prefix) + fileSafe(names[b]) + ".png";
      const auto png = renderHeatmapPng(result.pair(a, b), result.transitions, opt.search.threshold);
      writeFileAtomic((out / name).string(), std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
      written.push_back(name);
    }
  return written;
}

// Every pair of distinct kept clips reachable both ways (the graph after pruning).
bool stronglyConnected(const MotionGraph& graph) {
  bool all = true;
  for (size_t c = 0; c < graph.clips.size(); ++c)
    for (size_t d = 0; d < graph.clips.size(); ++d) {
      bool reach = false;
      for (const auto& row : graph.wait[c]) reach = reach || row[d] >= 0;
      all = all && reach;
    }
  return all;
}

nlohmann::json clipsReport(const LinkOptions& opt, const LinkInput& in) {
  nlohmann::json jclips = nlohmann::json::array();
  for (size_t c = 0; c < in.clips.size(); ++c) {
    // Frames per part count: only equal counts can match, so this explains empty rows.
    std::map<std::string, int> parts;
    for (const auto& s : in.clips[c].frames) ++parts[s.valid ? std::to_string(s.parts.size()) : "invalid"];
    jclips.push_back({{"name", in.clips[c].name}, {"file", opt.clips[c]}, {"frames", in.clips[c].frames.size()},
                      {"frames_by_part_count", parts}});
  }
  return jclips;
}

nlohmann::json parametersReport(const LinkOptions& opt) {
  return {{"window", opt.search.window}, {"threshold_m", opt.search.threshold},
          {"sample_rate", opt.search.match.sample_rate}, {"coarse_steps", opt.search.match.coarse_steps},
          {"prune", opt.search.prune},
          {"transitions_per_pair", opt.selection.per_pair},
          {"transition_spacing", opt.selection.spacing},
          {"min_jump_s", opt.search.min_jump_s},
          {"max_wait_s", opt.max_wait_s},
          {"min_transition_frames", opt.pacing.min_frames},
          {"max_transition_frames", opt.pacing.max_frames}};
}

// The waits a visitor meets with the transition clips as planned, and the lengths planned.
void waitsReport(const MotionGraph& planned_graph, const WaitSummary& ws, const Selection& sel, nlohmann::json& report) {
  const double fps = planned_graph.clips.empty() ? 30.0 : planned_graph.clips[0].fps;
  std::map<uint32_t, int> lengths;
  for (const auto& t : planned_graph.transitions) ++lengths[t.length];
  nlohmann::json hist = nlohmann::json::object();
  for (const auto& [len, n] : lengths) hist[std::to_string(len)] = n;
  report["waits"] = {{"median_frames", ws.median_frames}, {"worst_frames", ws.worst_frames},
                     {"median_s", round3(ws.median_frames / fps)}, {"worst_s", round3(ws.worst_frames / fps)},
                     {"frame_clip_pairs", ws.count}, {"planned_pairs_over_max_wait", sel.density.waits_over}};
  report["pacing"] = {{"clip_skeleton_speed_p99_m_per_frame", round3(sel.speed * 1000) / 1000},
                      {"transition_frames", hist}};
}

}  // namespace

LinkPlan planLink(const LinkOptions& opt, bool cuts, const SearchFn& search) {
  Stopwatch total;
  MUGEN_CHECK(!opt.clips.empty(), "link", "no clip files given");
  MUGEN_CHECK(!opt.out.empty(), "link --out", "no graph folder given");

  // 1. Read every clip's skeletons.
  Stopwatch sw_read;
  LinkInput in = readClips(opt);
  const double seconds_read = sw_read.seconds();
  std::error_code ec;
  fs::create_directories(opt.out, ec);
  MUGEN_CHECK(fs::is_directory(opt.out), opt.out, "cannot create the graph folder" << (ec ? ": " + ec.message() : ""));
  const fs::path out = fs::absolute(opt.out);
  for (size_t c = 0; c < in.clips.size(); ++c)
    in.graph_clips[c].file = fs::relative(fs::absolute(opt.clips[c]), out).generic_string();

  // 2. Search (here, or gathered from the match tasks of a split link).
  SearchResult result;
  if (search) {
    result = search(in.clips);
  } else {
    Progress progress("link: matching skeletons", searchWorkUnits(in.clips));
    result = searchTransitions(in.clips, opt.search, [&](size_t n) { progress.tick(n); });
  }
  spdlog::info("link: {} frame pairs, {} matched exactly, {} transitions found", result.stats.frame_pairs,
               result.stats.exact_pairs, result.transitions.size());

  // 3. The graph: the cheapest transitions of each clip pair, then exits for the waits.
  const Selection sel = selectTransitions(opt, result, in);
  LinkPlan plan;
  MotionGraph& graph = plan.graph;
  graph = assembleGraph(in.graph_clips, sel.selected);
  const SccSummary scc = pruneToLargestScc(graph);
  MUGEN_CHECK(!graph.clips.empty(), "link",
              "no transitions were found under the threshold of " << opt.search.threshold
                                                                  << " m, so there is no graph to play; try a larger --threshold");

  // 4. Front to front, then 5. each transition paced by how far apart its poses are.
  Stopwatch sw_facing;
  std::map<std::string, const ClipSkeletons*> by_name;
  for (const auto& c : in.clips) by_name[c.name] = &c;
  const nlohmann::json facing = resolveHalfTurns(graph, out.string(), by_name, opt.search.match, opt.facing);
  const double seconds_facing = sw_facing.seconds();
  const size_t dropped_facing = dropWrongFacing(graph, facing);
  for (Transition& t : graph.transitions) {
    const Skeleton& a = by_name.at(graph.clips[t.from_clip].name)->frames[t.from_frame];
    const Skeleton& b = by_name.at(graph.clips[t.to_clip].name)->frames[t.to_frame];
    t.length = static_cast<uint32_t>(
        transitionFrames(poseTravel(a, b, t.yaw, t.translation, opt.pacing.sample_rate), sel.speed, opt.pacing));
  }
  // The waits a visitor meets with the transition clips as planned (also when they are not built).
  MotionGraph planned_graph = graph;
  computeWaits(planned_graph);
  const WaitSummary waits = summariseWaits(planned_graph);
  if (cuts)
    for (Transition& t : graph.transitions) t.length = 0;

  // 6. The table and the heatmaps.
  std::vector<std::string> names;
  for (const auto& c : in.clips) names.push_back(c.name);
  const nlohmann::json table = transitionTable(result, names);
  const std::vector<std::string> written = writeTables(opt, out, result, names, table);

  // 7. The report, but for what the built graph decides (finishLink).
  nlohmann::json& report = plan.report;
  report["command"] = "link";
  report["graph_dir"] = out.string();
  report["clips"] = clipsReport(opt, in);
  report["invalid_skeletons"] = in.invalid;
  report["parameters"] = parametersReport(opt);
  const SearchStats& st = result.stats;
  report["search"] = {{"frames", st.frames}, {"frame_pairs", st.frame_pairs}, {"matchable_pairs", st.matchable_pairs},
                      {"exact_pairs", st.exact_pairs}, {"windows", st.windows}, {"windows_decided_by_bound", st.windows_by_bound},
                      {"transitions_found", result.transitions.size()},
                      {"transitions_kept", sel.selected.size()},
                      {"transitions_kept_cheapest", sel.kept_cheapest},
                      {"transitions_added_for_waits", sel.density.added},
                      {"transitions_dropped_facing", dropped_facing}};
  waitsReport(planned_graph, waits, sel, report);
  report["facing"] = facingSummary(facing, graph);
  report["transitionable"] = table;
  nlohmann::json dropped = nlohmann::json::array();
  for (const auto& n : scc.dropped_clips) dropped.push_back(n);
  report["graph"] = {{"frames", scc.frames_total}, {"frames_in_largest_scc", scc.frames_kept},
                     {"dropped_clips", dropped}, {"transitions_dropped", scc.transitions_dropped}};
  report["outputs"] = written;
  report["timings_s"] = {{"read", seconds_read}, {"prepare", st.seconds_prepare}, {"bound", st.seconds_bound},
                         {"exact", st.seconds_exact}, {"select", st.seconds_select},
                         {"pacing", sel.seconds_pace}, {"exits", sel.seconds_density}, {"facing", seconds_facing},
                         {"plan", total.seconds()}};
  return plan;
}

nlohmann::json finishLink(const LinkOptions& opt, LinkPlan plan, double seconds) {
  MotionGraph& graph = plan.graph;
  findLoops(graph);
  computeWaits(graph);
  graph.save((fs::absolute(opt.out) / "graph.json").string());
  nlohmann::json& report = plan.report;
  report["graph"]["clips"] = graph.clips.size();
  report["graph"]["transitions"] = graph.transitions.size();
  report["graph"]["loops"] = graph.loops.size();
  report["graph"]["strongly_connected"] = stronglyConnected(graph);
  report["timings_s"]["total"] = seconds;
  writeReport(opt.report, report);
  return report;
}

nlohmann::json runLink(const LinkOptions& opt, TransitionBuilder* builder) {
  Stopwatch total;
  LinkPlan plan = planLink(opt, builder == nullptr);
  MotionGraph& graph = plan.graph;
  if (builder && !graph.transitions.empty()) {
    Progress progress("link: building transition clips", graph.transitions.size());
    for (size_t t = 0; t < graph.transitions.size(); ++t) {
      builder->build(graph, t, graph.transitions[t]);
      progress.tick();
    }
  }
  return finishLink(opt, std::move(plan), total.seconds());
}

void addLinkCommand(CLI::App& app) {
  auto opt = std::make_shared<LinkOptions>();
  CLI::App* sub = app.add_subcommand(
      "link",
      "Links clips into a motion graph: matches every frame's skeleton against every other clip's (a clip's own "
      "included), finds the transitionable frames and the transitions, and writes graph.json, the table of "
      "transitionable frames and a cost heatmap per clip pair into GRAPH_DIR.");
  sub->add_option("clips", opt->clips, "clip files (mugen-preprocess reconstruct output)")->required();
  sub->add_option("--out", opt->out, "graph folder to write (created if missing)")->required();
  sub->add_option("--window", opt->search.window, "N: the cost of joining two frames sums the 2N+1 frame pairs around them")
      ->capture_default_str();
  sub->add_option("--threshold", opt->search.threshold,
                  "metres: a window joins when its mean distance per skeleton point is at most this")
      ->capture_default_str();
  sub->add_option("--sample-rate", opt->search.match.sample_rate,
                  "R of the resampling: a part of n thinned points keeps ceil(n/R)+1")
      ->capture_default_str();
  sub->add_option("--transitions-per-pair", opt->selection.per_pair,
                  "K: per ordered clip pair keep the K cheapest transitions (0: every local minimum)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--transition-spacing", opt->selection.spacing,
                  "N: transitions kept for one clip pair leave from source frames at least N apart")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--min-jump", opt->search.min_jump_s,
                  "seconds: a transition from a clip to itself moves at least this far along it, forward or back")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--max-wait", opt->max_wait_s,
                  "seconds: exits are added until every frame sees every clip playing within this (0: none added)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  sub->add_flag("--facing-from-skeletons", [opt](int64_t) { opt->facing.use_surfaces = false; },
                "choose front or back by the skeleton cost alone, not by comparing the surfaces");
  sub->add_flag("--exact", [opt](int64_t) { opt->search.prune = false; },
                "match every frame pair exactly instead of pruning with the lower bound (slow; same result)");
  sub->add_flag("--no-heatmaps", [opt](int64_t) { opt->heatmaps = false; }, "do not write the heatmap PNGs");
  sub->add_option("--report", opt->report, "write a JSON summary of the run here");
  auto transitions = std::make_shared<transition::BuilderOptions>();
  auto no_transitions = std::make_shared<bool>(false);
  sub->add_option("--min-transition-frames", opt->pacing.min_frames,
                  "least in-between frames of a transition clip (near poses)")
      ->capture_default_str()
      ->check(CLI::Range(1, 240));
  sub->add_option("--max-transition-frames", opt->pacing.max_frames,
                  "most in-between frames of a transition clip (far poses)")
      ->capture_default_str()
      ->check(CLI::Range(1, 240));
  sub->add_flag("--no-transitions", *no_transitions,
                "write no transition clips: every transition is a cut (aligned, but a visible jump)");
  auto split = std::make_shared<SplitOptions>();
  sub->add_option("--stage", split->stage,
                  "run one stage of a split link (docs/cluster.md): match, plan, build or finish")
      ->check(CLI::IsMember({"match", "plan", "build", "finish"}));
  sub->add_option("--parts", split->parts, "with --stage: the folder of the stages' partial results");
  sub->add_option("--task", split->task, "with --stage match or build: the task (default: SLURM_ARRAY_TASK_ID)")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--match-groups", split->match_groups,
                  "with --stage: the clips are cut into G groups, one match task per pair of groups (1: the plan "
                  "stage searches)")
      ->capture_default_str();
  sub->add_option("--build-tasks", split->build_tasks, "with --stage: the transition clips are built by N tasks")
      ->capture_default_str();
  sub->callback([opt, transitions, no_transitions, split] {
    const int rc = runMain("preprocess", [&] {
      MUGEN_CHECK(opt->pacing.min_frames <= opt->pacing.max_frames, "link --min-transition-frames",
                  "the least (" << opt->pacing.min_frames << ") is above the most (" << opt->pacing.max_frames << ")");
      opt->pacing.sample_rate = opt->search.match.sample_rate;
      transitions->sample_rate = opt->search.match.sample_rate;
      if (!split->stage.empty()) {
        const nlohmann::json report = runLinkStage(*opt, *split, *no_transitions, *transitions);
        if (split->stage != "finish") writeReport(opt->report, report);
        return 0;
      }
      if (*no_transitions) {
        runLink(*opt);
        return 0;
      }
      std::error_code ec;
      fs::create_directories(opt->out, ec);
      transition::TransitionClipBuilder builder(opt->out, *transitions);
      nlohmann::json report = runLink(*opt, &builder);
      report["transition_clips"] = builder.report();
      writeReport(opt->report, report);
      return 0;
    });
    if (rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace mugen::link
