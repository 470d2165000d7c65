// The link step split into stages that run as separate processes (Slurm array tasks, see
// docs/cluster.md), giving the graph folder a whole `link` gives:
//   match   task k of matchTaskCount(G): the clips are cut into G groups; task (g, h), g <= h,
//           searches the clips of both groups and keeps the clip pairs between them (within g
//           for g == h), written to PARTS/match-k.bin
//   plan    gathers the match parts (or, with G = 1, searches itself), then selection, facing,
//           pacing, the tables and heatmaps: PARTS/plan.json
//   build   task k of N builds the transition clips t with t % N == k: PARTS/build-k.json
//   finish  loops, waits, graph.json (last) and the report
// Each part is written atomically, so a part that exists is complete.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "preprocess/link/link_command.h"

namespace mugen::transition {
struct BuilderOptions;
}

namespace mugen::link {

struct SplitOptions {
  std::string stage;      // "match", "plan", "build" or "finish"
  std::string parts;      // folder of the stages' partial results
  int task = -1;          // match and build: the array task (-1: SLURM_ARRAY_TASK_ID)
  int match_groups = 1;   // G; 1: the plan stage searches itself
  int build_tasks = 1;    // N
};

int matchTaskCount(int groups);
// The groups (g, h), g <= h, of match task k, row by row.
std::pair<int, int> matchTaskGroups(int groups, int task);
// Clips [first, end) of each group: nearly equal, in the given order.
std::vector<std::pair<int, int>> clipGroups(int clips, int groups);

std::string matchPartPath(const std::string& parts, int task);
std::string planPath(const std::string& parts);
std::string buildPartPath(const std::string& parts, int task);

// Runs one stage; returns its report (the finish stage: the link report, also written to
// options.report).
nlohmann::json runLinkStage(const LinkOptions& options, const SplitOptions& split, bool cuts,
                            const transition::BuilderOptions& builder);

}  // namespace mugen::link
