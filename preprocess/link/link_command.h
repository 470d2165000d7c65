// `mugen-preprocess link CLIP_FILE... --out GRAPH_DIR`: reads the clips' skeletons, searches the
// transitions, builds the motion graph and writes graph.json, the table of transitionable frames
// and the cost heatmaps into GRAPH_DIR.
#pragma once

#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "preprocess/link/facing.h"
#include "preprocess/link/graph_build.h"
#include "preprocess/link/pacing.h"
#include "preprocess/link/search.h"

namespace CLI {
class App;
}

namespace mugen::link {

struct LinkOptions {
  std::vector<std::string> clips;
  std::string out;
  SearchParams search;
  TransitionSelection selection;
  // Exits added until every frame sees every clip playing within this many seconds
  // (densifyExits; 0: none added).
  double max_wait_s = 0.9;
  PacingOptions pacing;  // each transition's length from its poses' distance
  FacingOptions facing;  // front or back from the surfaces
  bool heatmaps = true;
  std::string report;  // --report FILE; empty: none
};

// Every clip's skeletons, checked as the link step checks them (names differ, frames > 0).
std::vector<ClipSkeletons> readLinkClips(const LinkOptions& options);

// The link step up to the transition clips: reads the clips, searches (or takes `search`'s result,
// gathered from the match tasks of a split link), selects, settles facing and pacing, writes the
// tables and heatmaps. `graph` holds the planned lengths (0 with `cuts`), no loops or waits yet;
// `report` all but what the built graph decides.
struct LinkPlan {
  MotionGraph graph;
  nlohmann::json report;
};
using SearchFn = std::function<SearchResult(const std::vector<ClipSkeletons>&)>;
LinkPlan planLink(const LinkOptions& options, bool cuts, const SearchFn& search = {});

// The last step, once every transition clip is built (plan.graph's clip_file and length filled):
// loops and waits, graph.json (written last, atomically), the report. Returns the report.
nlohmann::json finishLink(const LinkOptions& options, LinkPlan plan, double seconds);

// Runs the whole link step; returns the report (also written to options.report). `builder`,
// when given, makes each transition's clip (docs/transitions.md); without it transitions are cuts.
nlohmann::json runLink(const LinkOptions& options, TransitionBuilder* builder = nullptr);

// The transitionable-frame table (the reference's Table 1) as JSON and as Markdown.
nlohmann::json transitionTable(const SearchResult& r, const std::vector<std::string>& names);
std::string transitionTableMarkdown(const nlohmann::json& table);

void addLinkCommand(CLI::App& app);

}  // namespace mugen::link
