// Front or back for every transition of the graph. The search's alignment of a transition's
// centre pair comes from the skeletons alone, which match nearly as well half a turn away (a
// person is nearly symmetric under a half turn). Here both half-turn basins are searched
// explicitly (matchHalfTurnBasins) and the alignment is chosen by the reconstructed surfaces:
// the two frames' coloured meshes compared after each alignment (transition/half_turn.h). Clips
// without meshes fall back to the lower skeleton cost. Then the transitions of each clip pair vote
// (weighted by their margins) on how the two takes face each other, and a transition half a turn
// from that takes its other basin.
#pragma once

#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "core/graph.h"
#include "preprocess/link/search.h"
#include "preprocess/transition/half_turn.h"

namespace mugen::link {

struct FacingOptions {
  bool use_surfaces = true;  // false: the lower skeleton cost decides
  transition::SurfaceDistanceOptions surface;
};

// Sets every transition's yaw and (horizontal) translation to the chosen basin's. `graph_dir`:
// where the graph's clip files are relative to; `skeletons`: each clip's skeletons by name.
// Returns one entry per transition: both basins' yaws, skeleton costs and surface distances,
// which won, and by what margin; an entry with "dropped" is a transition that agrees with its
// clip pair's facing in neither basin, which the caller removes from the graph.
nlohmann::json resolveHalfTurns(MotionGraph& graph, const std::string& graph_dir,
                                const std::map<std::string, const ClipSkeletons*>& skeletons,
                                const MatchParams& match, const FacingOptions& options);

}  // namespace mugen::link
