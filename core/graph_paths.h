// Paths through a motion graph at the level of content frames: which frames can go on playing
// forever, and the shortest wait from any frame until another clip is playing. The runtime's
// player steers by it; graph.json stores no wait table.
//
// A *state* is one displayed content frame of a clip: (clip c, frame f). From it, one content
// step goes to (c, f + 1) when that frame exists; a transition t with from_clip c and from_frame
// f goes, after its `length` in-between frames, to (t.to_clip, t.to_frame), costing length + 1
// steps. The last frame of a clip has no plain successor.
#pragma once

#include <cstdint>
#include <vector>

#include "core/graph.h"

namespace mugen {

struct GraphPaths {
  // alive[c][f]: an endless path starts at (c, f) (playback from there never dead-ends).
  std::vector<std::vector<uint8_t>> alive;
  // wait[c][f][d]: fewest content steps from (c, f) until a frame of clip d is displayed, along
  // alive states only; 0 when c == d; -1 when d cannot be reached.
  std::vector<std::vector<std::vector<int32_t>>> wait;
};

// `excluded_clips[c]` true (optional): clip c and every transition touching it are left out,
// as when a clip failed while streaming.
GraphPaths computeGraphPaths(const MotionGraph& graph,
                             const std::vector<bool>& excluded_clips = {});

// Outgoing transitions per state: out[c][f] lists transition indices leaving (c, f).
std::vector<std::vector<std::vector<int>>> transitionsByFrame(const MotionGraph& graph);

}  // namespace mugen
