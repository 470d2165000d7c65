// The player walks a motion graph one content frame at a time: clip frames, then a transition's
// in-between frames, then the target clip from its entry frame. Three modes:
//   loop        — one clip, closed by its loop transition;
//   random      — a director: each clip plays at least a minimum segment, then leaves by a way
//                 out drawn by weight, favouring frames, clips and transitions not seen lately;
//   interactive — plays the current motion; a request to switch takes the earliest path.
// It only ever chooses moves that keep an endless path ahead (core/graph_paths.h), so playback
// never dead-ends. It knows nothing of rendering or files: the renderer asks it what to show.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <map>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "core/graph.h"
#include "core/graph_paths.h"

namespace mugen::runtime {

enum class PlayMode { kLoop, kRandom, kInteractive };
PlayMode parsePlayMode(const std::string& s);  // throws mugen::Error
const char* playModeName(PlayMode m);

struct PlayerOptions {
  PlayMode mode = PlayMode::kRandom;
  std::string start_clip;                 // empty: the first clip
  std::map<std::string, double> weights;  // random mode; missing clips weigh 1
  uint64_t seed = 1;
  // Random mode: once in a clip, play at least this long (or up to its last way out).
  double min_segment_s = 1.5;
};

// What to display for one content frame.
struct ContentFrame {
  int clip = -1;        // >= 0 when a clip frame is shown
  int transition = -1;  // >= 0 when a transition's in-between frame is shown
  uint32_t frame = 0;   // frame within the clip or the transition clip
  // Places the content in the world: the alignments of every transition taken so far.
  Eigen::Isometry3d world_from_content = Eigen::Isometry3d::Identity();
};

struct PlayerEvent {
  enum class Kind { kTransition, kRequest, kRequestServed, kClipRemoved } kind;
  uint64_t step = 0;   // content step at which it happened
  int clip = -1;       // target clip (transition, request, served) or removed clip
  int transition = -1;
  int32_t wait = -1;   // request: predicted wait; served: measured wait
};

class Player {
 public:
  Player(const MotionGraph& graph, PlayerOptions options);

  const ContentFrame& current() const { return current_; }
  uint64_t step() const { return step_; }
  // Advances one content frame and returns what is now displayed.
  const ContentFrame& advance();

  // Interactive mode (also honoured in the others): switch to `clip` as soon as the graph
  // allows. Returns the predicted wait in content frames (-1 when unreachable; the request is
  // then dropped).
  int32_t request(int clip);
  std::optional<int> pendingRequest() const { return request_; }

  // Takes a clip out of the graph (e.g. it failed while streaming); playback goes on elsewhere.
  void removeClip(int clip);

  std::vector<PlayerEvent> takeEvents();
  const GraphPaths& paths() const { return paths_; }
  const MotionGraph& graph() const { return graph_; }

 private:
  int chooseTransition();  // -1: continue in the clip
  int chooseRandom(const std::vector<int>& options, bool cont);
  int planExit();          // random mode: the transition that ends this clip's segment
  bool planValid(int t) const;
  bool usable(int t) const;  // neither end removed, target alive
  double planScore(int t, uint32_t segment_frames) const;
  void markShown();
  bool canContinue() const;
  void enterTransition(int t);
  void enterClip(int clip, uint32_t frame);
  void recompute();

  MotionGraph graph_;
  PlayerOptions options_;
  GraphPaths paths_;
  std::vector<std::vector<std::vector<int>>> out_;
  std::vector<bool> removed_;
  std::mt19937_64 rng_;
  ContentFrame current_;
  int home_clip_ = 0;  // loop mode's clip; interactive mode's current motion
  std::optional<int> request_;
  uint64_t request_step_ = 0;
  uint64_t step_ = 0;
  std::vector<PlayerEvent> events_;
  // The random-mode director's memory: when each frame, clip and transition was last shown or
  // taken (step + 1; 0: never), the planned exit of the current segment and where it began.
  std::vector<std::vector<uint64_t>> frame_shown_;
  std::vector<uint64_t> clip_shown_, transition_taken_;
  int plan_ = -1, last_transition_ = -1;
  uint64_t segment_played_ = 0;  // frames of this clip shown since it was entered from another
  uint64_t fresh_horizon_ = 1;
  std::vector<std::vector<int64_t>> last_other_exit_;  // a frame not shown for this many steps counts as fresh
};

}  // namespace mugen::runtime
