// The motion graph built from the transition search: clips, transitions with their cost and
// alignment, pruned to the largest strongly connected component so that playback never
// dead-ends, and the wait table (for every frame, the shortest wait until each clip can play).
//
// Connectivity is judged per frame, not per clip: a frame steps to the next frame of its clip
// and, where a transition leaves it, to the transition's target frame. A clip's tail after its
// last way out is a dead end even when the clip as a whole is linked, so transitions into it
// are dropped.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "core/graph.h"
#include "preprocess/link/search.h"

namespace mugen::link {

// Plugged in per edge by the link command: fills t.clip_file and t.length (the transition
// clip's frames) for transition `index` of `graph`. Without one, transitions are cuts
// (clip_file empty, length 0).
class TransitionBuilder {
 public:
  virtual ~TransitionBuilder() = default;
  virtual void build(const MotionGraph& graph, size_t index, Transition& t) = 0;
};

// Which of the search's candidates become edges. The local minima of the window cost lie a few
// frames apart, so a clip pair can have dozens; each costs a transition clip (seconds to build,
// megabytes on disk) while adding little to how soon a motion can be reached. Per ordered clip
// pair the cheapest are kept, each at least `spacing` source frames from the others kept, at most
// `per_pair` of them (0: keep every candidate).
struct TransitionSelection {
  int per_pair = 3;
  int spacing = 10;
};

// The kept candidates, in their original order.
std::vector<TransitionCandidate> selectTransitions(const std::vector<TransitionCandidate>& candidates,
                                                   const TransitionSelection& selection);
// The same choice as a mask over the candidates (1: kept).
std::vector<char> selectTransitionMask(const std::vector<TransitionCandidate>& candidates,
                                       const TransitionSelection& selection);

// Exits dense enough for a visitor: a request at any frame of the largest strongly connected
// component should see the requested clip playing within max_wait_s. While some frame waits
// longer for some clip (the longest wait first), the candidate that shortens that wait the most
// is added (ties: the cheaper); a wait that no candidate shortens is left as it is. Waits count
// each transition with its planned length (lengths[i] in-between frames of candidate i).
struct ExitDensityResult {
  size_t added = 0;
  int worst_wait_frames = 0;   // after densifying, over the component's frames and every other clip
  double median_wait_frames = 0;
  size_t waits_over = 0;       // (frame, clip) pairs still over max_wait_s
};
ExitDensityResult densifyExits(const std::vector<GraphClip>& clips, const std::vector<TransitionCandidate>& candidates,
                               const std::vector<uint32_t>& lengths, double max_wait_s, std::vector<char>* keep);

// Waits of the component's frames (every clip but the frame's own): median and worst, in frames.
// `graph` must have its waits computed.
struct WaitSummary {
  double median_frames = 0;
  int worst_frames = 0;
  size_t count = 0;
};
WaitSummary summariseWaits(const MotionGraph& graph);

// Clips and every candidate as a transition (cuts), in the candidates' order.
MotionGraph assembleGraph(const std::vector<GraphClip>& clips,
                          const std::vector<TransitionCandidate>& candidates);

struct SccSummary {
  size_t frames_total = 0;
  size_t frames_kept = 0;  // frames in the largest strongly connected component
  size_t clips_dropped = 0;
  size_t transitions_dropped = 0;
  std::vector<std::string> dropped_clips;
  // For each transition of the graph before pruning, its index after (-1: dropped).
  std::vector<int> transition_map;
};

// Keeps the transitions whose both ends lie in the largest strongly connected component of the
// frame graph, and the clips with at least one frame in it (clip indices are renumbered).
SccSummary pruneToLargestScc(MotionGraph& graph);

// Strongly connected components of the frame graph: component id per frame, clip by clip.
std::vector<std::vector<int>> frameComponents(const MotionGraph& graph, int* component_count);

// Fills graph.wait: a step to the next frame costs 1, a transition its clip's length + 1 (the
// transition's frames, then the target frame). Unreachable: -1.
void computeWaits(MotionGraph& graph);

// A transition from a clip to an earlier (or the same) frame of itself closes a loop.
void findLoops(MotionGraph& graph);

}  // namespace mugen::link
