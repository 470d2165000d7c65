#include "runtime/player/player.h"

#include <algorithm>
#include <limits>

#include "core/error.h"

namespace mugen::runtime {

PlayMode parsePlayMode(const std::string& s) {
  if (s == "loop") return PlayMode::kLoop;
  if (s == "random") return PlayMode::kRandom;
  if (s == "interactive") return PlayMode::kInteractive;
  throw Error("--mode", "unknown play mode '" + s + "' (loop, random, interactive)");
}

const char* playModeName(PlayMode m) {
  switch (m) {
    case PlayMode::kLoop: return "loop";
    case PlayMode::kRandom: return "random";
    case PlayMode::kInteractive: return "interactive";
  }
  return "?";
}

namespace {

// A_from_B for a transition: p_source = R_z(yaw) * p_target + translation.
Eigen::Isometry3d sourceFromTarget(const Transition& t) {
  Eigen::Isometry3d m = Eigen::Isometry3d::Identity();
  m.linear() = Eigen::AngleAxisd(t.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  m.translation() = t.translation;
  return m;
}

}  // namespace

Player::Player(const MotionGraph& graph, PlayerOptions options)
    : graph_(graph), options_(std::move(options)), rng_(options_.seed) {
  MUGEN_CHECK(!graph_.clips.empty(), "graph", "the motion graph has no clips");
  removed_.assign(graph_.clips.size(), false);
  out_ = transitionsByFrame(graph_);
  recompute();

  home_clip_ = 0;
  if (!options_.start_clip.empty()) {
    home_clip_ = graph_.clipIndex(options_.start_clip);
    MUGEN_CHECK(home_clip_ >= 0, "start clip", "the graph has no clip '" << options_.start_clip << "'");
  }
  // Start at the clip's first frame from which playback can go on forever.
  const auto& alive = paths_.alive[home_clip_];
  const auto it = std::find(alive.begin(), alive.end(), 1);
  MUGEN_CHECK(it != alive.end(), "clip " + graph_.clips[home_clip_].name,
              "no frame of this clip leads to endless playback (no transition leaves it)");
  if (options_.mode == PlayMode::kLoop) {
    bool has_loop = false;
    for (const Loop& l : graph_.loops) has_loop |= l.clip == home_clip_;
    for (const Transition& t : graph_.transitions)
      has_loop |= t.from_clip == home_clip_ && t.to_clip == home_clip_;
    MUGEN_CHECK(has_loop, "clip " + graph_.clips[home_clip_].name,
                "loop mode needs a loop transition from this clip to itself; the graph has none");
  }
  current_.clip = home_clip_;
  current_.frame = static_cast<uint32_t>(it - alive.begin());
}

void Player::recompute() {
  paths_ = computeGraphPaths(graph_, removed_);
}

bool Player::canContinue() const {
  const int c = current_.clip;
  const uint32_t next = current_.frame + 1;
  return next < graph_.clips[c].frames && paths_.alive[c][next];
}

int Player::chooseTransition() {
  const int c = current_.clip;
  const uint32_t f = current_.frame;
  std::vector<int> options;
  for (int t : out_[c][f]) {
    const Transition& tr = graph_.transitions[t];
    if (removed_[tr.from_clip] || removed_[tr.to_clip]) continue;
    if (!paths_.alive[tr.to_clip][tr.to_frame]) continue;
    options.push_back(t);
  }
  const bool cont = canContinue();
  if (options.empty()) return -1;

  // Cost (content steps) to reach clip d by continuing or by taking transition t.
  auto viaContinue = [&](int d) -> int64_t {
    if (!cont) return std::numeric_limits<int64_t>::max();
    const int32_t w = paths_.wait[c][f + 1][d];
    return w < 0 ? std::numeric_limits<int64_t>::max() : 1 + static_cast<int64_t>(w);
  };
  auto viaTransition = [&](int t, int d) -> int64_t {
    const Transition& tr = graph_.transitions[t];
    const int32_t w = paths_.wait[tr.to_clip][tr.to_frame][d];
    return w < 0 ? std::numeric_limits<int64_t>::max()
                 : static_cast<int64_t>(tr.length) + 1 + w;
  };
  // The option that reaches d soonest; continuing wins ties (no needless transitions).
  auto fastestTo = [&](int d) {
    int best = -1;
    int64_t best_cost = viaContinue(d);
    for (int t : options) {
      const int64_t cost = viaTransition(t, d);
      if (cost < best_cost) {
        best_cost = cost;
        best = t;
      }
    }
    return best;
  };
  // The loop back into clip h: a transition from h to h, preferring the graph's named loops
  // and, among those, the one that jumps back furthest.
  auto loopHere = [&](int h) {
    int best = -1;
    int64_t best_jump = std::numeric_limits<int64_t>::min();
    for (int t : options) {
      const Transition& tr = graph_.transitions[t];
      if (tr.from_clip != h || tr.to_clip != h) continue;
      bool named = false;
      for (const Loop& l : graph_.loops) named |= l.transition == t;
      const int64_t jump = static_cast<int64_t>(tr.from_frame) - tr.to_frame + (named ? 1000000 : 0);
      if (jump > best_jump) {
        best_jump = jump;
        best = t;
      }
    }
    return best;
  };

  if (request_) return fastestTo(*request_);

  switch (options_.mode) {
    case PlayMode::kLoop:
    case PlayMode::kInteractive: {
      // Stay in the home motion: loop back when a loop leaves this frame and either it is the
      // graph's named loop or going on would leave the clip for good.
      const int h = home_clip_;
      if (c == h) {
        const int loop = loopHere(h);
        if (loop < 0) return cont ? -1 : fastestTo(h);
        bool named = false;
        for (const Loop& l : graph_.loops) named |= l.transition == loop;
        if (named || !cont) return loop;
        // Not the named loop: take it only when no later frame of this clip loops back, so
        // that the whole clip plays before it repeats.
        for (uint32_t g = f + 1; g < graph_.clips[h].frames; ++g)
          for (int t : out_[h][g])
            if (graph_.transitions[t].to_clip == h) return -1;
        return loop;
      }
      return fastestTo(h);
    }
    case PlayMode::kRandom: {
      // Draw the next motion among the clips reachable from here (and the current one, when
      // playback can go on in it), by weight.
      std::vector<int> motions;
      for (int t : options) {
        const int d = graph_.transitions[t].to_clip;
        if (std::find(motions.begin(), motions.end(), d) == motions.end()) motions.push_back(d);
      }
      if (cont && std::find(motions.begin(), motions.end(), c) == motions.end()) motions.push_back(c);
      std::vector<double> w;
      for (int d : motions) {
        const auto it = options_.weights.find(graph_.clips[d].name);
        w.push_back(it == options_.weights.end() ? 1.0 : std::max(0.0, it->second));
      }
      double total = 0;
      for (double x : w) total += x;
      int pick = motions.front();
      if (total > 0) {
        std::uniform_real_distribution<double> u(0.0, total);
        double r = u(rng_);
        for (size_t i = 0; i < motions.size(); ++i) {
          if (r < w[i]) {
            pick = motions[i];
            break;
          }
          r -= w[i];
        }
      }
      if (pick == c && cont) return -1;
      // Cheapest (lowest cost) transition to the drawn motion.
      int best = -1;
      double best_cost = std::numeric_limits<double>::max();
      for (int t : options) {
        const Transition& tr = graph_.transitions[t];
        if (tr.to_clip == pick && tr.cost < best_cost) {
          best_cost = tr.cost;
          best = t;
        }
      }
      return best >= 0 ? best : options.front();
    }
  }
  return -1;
}

void Player::enterTransition(int t) {
  const Transition& tr = graph_.transitions[t];
  events_.push_back({PlayerEvent::Kind::kTransition, step_, tr.to_clip, t, -1});
  if (tr.length == 0) {
    current_.world_from_content = current_.world_from_content * sourceFromTarget(tr);
    enterClip(tr.to_clip, tr.to_frame);
    return;
  }
  current_.clip = -1;
  current_.transition = t;
  current_.frame = 0;
}

void Player::enterClip(int clip, uint32_t frame) {
  current_.clip = clip;
  current_.transition = -1;
  current_.frame = frame;
  if (request_ && *request_ == clip) {
    events_.push_back({PlayerEvent::Kind::kRequestServed, step_, clip, -1,
                       static_cast<int32_t>(step_ - request_step_)});
    request_.reset();
    home_clip_ = clip;
  }
}

const ContentFrame& Player::advance() {
  ++step_;
  if (current_.transition >= 0) {
    const Transition& tr = graph_.transitions[current_.transition];
    if (current_.frame + 1 < tr.length) {
      ++current_.frame;
    } else {
      current_.world_from_content = current_.world_from_content * sourceFromTarget(tr);
      enterClip(tr.to_clip, tr.to_frame);
    }
    return current_;
  }
  const int t = chooseTransition();
  if (t >= 0) {
    enterTransition(t);
  } else if (canContinue()) {
    enterClip(current_.clip, current_.frame + 1);
  } else {
    // Only reachable when the graph changed under us (a clip was removed): cut to the first
    // clip that can still play.
    removeClip(-1);
  }
  return current_;
}

int32_t Player::request(int clip) {
  MUGEN_CHECK(clip >= 0 && static_cast<size_t>(clip) < graph_.clips.size(), "request",
              "no clip with index " << clip);
  int32_t wait = -1;
  if (current_.transition >= 0) {
    const Transition& tr = graph_.transitions[current_.transition];
    const int32_t w = paths_.wait[tr.to_clip][tr.to_frame][clip];
    if (w >= 0) wait = static_cast<int32_t>(tr.length - 1 - current_.frame) + 1 + w;
  } else {
    wait = paths_.wait[current_.clip][current_.frame][clip];
  }
  events_.push_back({PlayerEvent::Kind::kRequest, step_, clip, -1, wait});
  if (wait < 0 || removed_[clip]) return -1;
  request_step_ = step_;
  request_ = clip;
  if (wait == 0) enterClip(current_.clip, current_.frame);  // already playing it
  return wait;
}

void Player::removeClip(int clip) {
  if (clip >= 0) {
    if (removed_[clip]) return;
    removed_[clip] = true;
    events_.push_back({PlayerEvent::Kind::kClipRemoved, step_, clip, -1, -1});
    recompute();
    if (request_ && *request_ == clip) request_.reset();
  }
  const bool in_removed =
      (current_.transition >= 0 &&
       (removed_[graph_.transitions[current_.transition].from_clip] ||
        removed_[graph_.transitions[current_.transition].to_clip])) ||
      (current_.clip >= 0 && (removed_[current_.clip] || !paths_.alive[current_.clip][current_.frame]));
  if (!in_removed) return;
  // Cut to the first frame that can still play forever, preferring the home clip.
  std::vector<int> order;
  if (!removed_[home_clip_]) order.push_back(home_clip_);
  for (size_t c = 0; c < graph_.clips.size(); ++c)
    if (!removed_[c] && static_cast<int>(c) != home_clip_) order.push_back(static_cast<int>(c));
  for (int c : order) {
    const auto& alive = paths_.alive[c];
    const auto it = std::find(alive.begin(), alive.end(), 1);
    if (it == alive.end()) continue;
    home_clip_ = c;
    enterClip(c, static_cast<uint32_t>(it - alive.begin()));
    return;
  }
  throw Error("graph", "no clip left that can play: every clip was removed or dead-ends");
}

std::vector<PlayerEvent> Player::takeEvents() {
  std::vector<PlayerEvent> e;
  e.swap(events_);
  return e;
}

}  // namespace mugen::runtime
