#include "runtime/player/player.h"

#include <algorithm>
#include <cmath>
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

Player::Player(const MotionGraph& graph, PlayerOptions options)
    : graph_(graph), options_(std::move(options)), rng_(options_.seed) {
  MUGEN_CHECK(!graph_.clips.empty(), "graph", "the motion graph has no clips");
  MUGEN_CHECK(options_.min_segment_s >= 0 && std::isfinite(options_.min_segment_s), "player.min_segment_s",
              "must be a finite number of seconds >= 0, not " << options_.min_segment_s);
  for (const auto& [name, w] : options_.weights) {
    MUGEN_CHECK(graph_.clipIndex(name) >= 0, "player.weights." + name, "the graph has no clip '" << name << "'");
    MUGEN_CHECK(w >= 0 && std::isfinite(w), "player.weights." + name, "weight " << w << " must be >= 0");
  }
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
  frame_shown_.resize(graph_.clips.size());
  for (size_t c = 0; c < graph_.clips.size(); ++c) frame_shown_[c].assign(graph_.clips[c].frames, 0);
  clip_shown_.assign(graph_.clips.size(), 0);
  transition_taken_.assign(graph_.transitions.size(), 0);
  current_.clip = home_clip_;
  current_.frame = static_cast<uint32_t>(it - alive.begin());
  markShown();
}

void Player::recompute() {
  paths_ = computeGraphPaths(graph_, removed_);
  // Fresh again once every playable frame could have been shown since.
  fresh_horizon_ = 1;
  for (const auto& a : paths_.alive)
    for (uint8_t x : a) fresh_horizon_ += x;
  plan_ = -1;
  // Per frame, the last frame at or after it with a usable way out to another clip (-1: none).
  last_other_exit_.assign(graph_.clips.size(), {});
  for (size_t c = 0; c < graph_.clips.size(); ++c) {
    auto& last = last_other_exit_[c];
    last.assign(graph_.clips[c].frames, -1);
    int64_t next = -1;
    for (int64_t g = static_cast<int64_t>(graph_.clips[c].frames) - 1; g >= 0; --g) {
      for (int t : out_[c][g])
        if (next < 0 && graph_.transitions[t].to_clip != static_cast<int>(c) && usable(t)) next = g;
      last[g] = next;
    }
  }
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
    case PlayMode::kRandom: return chooseRandom(options, cont);
  }
  return -1;
}

bool Player::usable(int t) const {
  const Transition& tr = graph_.transitions[t];
  return !removed_[tr.from_clip] && !removed_[tr.to_clip] && paths_.alive[tr.to_clip][tr.to_frame];
}

bool Player::planValid(int t) const {
  if (t < 0 || !usable(t)) return false;
  const Transition& tr = graph_.transitions[t];
  return tr.from_clip == current_.clip && tr.from_frame >= current_.frame;
}

int Player::chooseRandom(const std::vector<int>& options, bool cont) {
  if (!planValid(plan_)) plan_ = planExit();
  if (plan_ >= 0 && graph_.transitions[plan_].from_frame == current_.frame) return plan_;
  if (cont || options.empty()) return -1;
  return options.front();  // not reached: a valid plan lies ahead whenever the frame is alive
}

// Fresh frames the candidate shows (the rest of this segment and the start of the target's),
// the time since its clip and the transition were last seen, its weight, and the share of
// captured frames it keeps: all favour it. A self-transition counts its clip as just seen.
double Player::planScore(int t, uint32_t segment_frames) const {
  const Transition& tr = graph_.transitions[t];
  const int c = current_.clip;
  const int d = tr.to_clip;
  auto fresh = [&](int clip, uint32_t g) {
    const uint64_t s = frame_shown_[clip][g];
    return s == 0 || step_ + 1 - s > fresh_horizon_;
  };
  double fresh_frames = 0;
  for (uint32_t g = current_.frame + 1; g <= tr.from_frame; ++g) fresh_frames += fresh(c, g);
  const auto& alive = paths_.alive[d];
  for (uint32_t g = tr.to_frame; g < tr.to_frame + segment_frames && g < alive.size() && alive[g]; ++g)
    fresh_frames += fresh(d, g);
  const double fps = graph_.clips[c].fps;
  auto recency = [&](uint64_t shown, double tau_s) {
    if (shown == 0) return 1.0;
    const double age = static_cast<double>(step_ + 1 - shown) / fps;
    return 0.05 + 0.95 * (1.0 - std::exp(-age / tau_s));
  };
  const double clip_factor = d == c ? 0.05 : recency(clip_shown_[d], 5.0);
  const double transition_factor = recency(transition_taken_[t], 30.0);
  const auto w = options_.weights.find(graph_.clips[d].name);
  const double weight = w == options_.weights.end() ? 1.0 : std::max(0.0, w->second);
  // The stay the target allows before its last way out (a target entered near its end plays
  // only a glimpse), and the captured share of this stay, the in-betweens and that one.
  const int64_t last = last_other_exit_[d][tr.to_frame];
  const double stay = last < 0 || d == c ? segment_frames
                                         : std::min<double>(segment_frames, last - tr.to_frame + 1.0);
  const double reach = stay / segment_frames;
  const double here = static_cast<double>(segment_played_ + (tr.from_frame - current_.frame));
  const double captured = (here + stay) / (here + stay + tr.length);
  return weight * clip_factor * transition_factor * (1.0 + fresh_frames) * captured * reach * reach;
}

int Player::planExit() {
  const int c = current_.clip;
  const uint32_t f = current_.frame;
  if (c < 0) return -1;
  const double fps = graph_.clips[c].fps;
  const auto min_frames = static_cast<uint32_t>(std::max(1.0, std::round(options_.min_segment_s * fps)));
  // The segment ends once min_frames of it have played, or at the clip's last way out (to
  // another clip: a self-transition goes on with the motion) when that comes sooner.
  std::vector<int> exits;
  uint32_t last_other = 0, last_any = 0;
  bool any_other = false;
  for (uint32_t g = f; g < graph_.clips[c].frames; ++g)
    for (int t : out_[c][g])
      if (usable(t)) {
        exits.push_back(t);
        last_any = g;
        if (graph_.transitions[t].to_clip != c) {
          last_other = g;
          any_other = true;
        }
      }
  if (exits.empty()) return -1;
  const uint32_t last_exit = any_other ? last_other : last_any;
  const uint64_t to_play = segment_played_ >= min_frames ? 0 : min_frames - segment_played_;
  const auto earliest = static_cast<uint32_t>(std::min<uint64_t>(f + to_play, last_exit));
  auto weightOf = [&](int t) {
    const auto w = options_.weights.find(graph_.clips[graph_.transitions[t].to_clip].name);
    return w == options_.weights.end() ? 1.0 : w->second;
  };
  // Candidates: the exits past the earliest frame; never one into a clip of weight 0, nor the
  // transition just taken, while another exists.
  std::vector<int> candidates;
  for (int pass = 0; pass < 3 && candidates.empty(); ++pass)
    for (int t : exits) {
      if (graph_.transitions[t].from_frame < earliest) continue;
      if (pass < 1 && t == last_transition_) continue;
      if (pass < 2 && weightOf(t) <= 0) continue;
      candidates.push_back(t);
    }
  std::vector<double> scores;
  double total = 0;
  for (int t : candidates) {
    const double s = std::pow(planScore(t, min_frames), 2.0);
    scores.push_back(s);
    total += s;
  }
  if (!(total > 0)) return candidates.front();
  double r = std::uniform_real_distribution<double>(0.0, total)(rng_);
  for (size_t i = 0; i < candidates.size(); ++i) {
    if (r < scores[i]) return candidates[i];
    r -= scores[i];
  }
  return candidates.back();
}

void Player::markShown() {
  if (current_.clip < 0) return;
  frame_shown_[current_.clip][current_.frame] = step_ + 1;
  ++segment_played_;
  clip_shown_[current_.clip] = step_ + 1;
}

void Player::enterTransition(int t) {
  const Transition& tr = graph_.transitions[t];
  events_.push_back({PlayerEvent::Kind::kTransition, step_, tr.to_clip, t, -1});
  transition_taken_[t] = step_ + 1;
  last_transition_ = t;
  if (tr.length == 0) {
    current_.world_from_content = current_.world_from_content * tr.sourceFromTarget();
    enterClip(tr.to_clip, tr.to_frame);
    return;
  }
  current_.clip = -1;
  current_.transition = t;
  current_.frame = 0;
}

void Player::enterClip(int clip, uint32_t frame) {
  // A self-transition keeps the segment going (the motion goes on); any other move starts one.
  const bool step_on = current_.transition < 0 && clip == current_.clip &&
                       (frame == current_.frame + 1 || frame == current_.frame);
  const int from = current_.transition >= 0 ? graph_.transitions[current_.transition].from_clip : current_.clip;
  if (!step_on) plan_ = -1;
  if (from != clip) segment_played_ = 0;
  const bool shown_again = step_on && frame == current_.frame;
  current_.clip = clip;
  current_.transition = -1;
  current_.frame = frame;
  if (!shown_again) markShown();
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
      current_.world_from_content = current_.world_from_content * tr.sourceFromTarget();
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
