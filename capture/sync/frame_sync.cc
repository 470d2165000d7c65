#include "capture/sync/frame_sync.h"

#include <algorithm>
#include <cmath>
#include <iterator>

#include "core/error.h"

namespace mugen::capture {

FrameSync::FrameSync(size_t cameras, SyncMode mode, double fps, double tolerance_s, double patience_s)
    : n_(cameras),
      mode_(mode),
      period_(1.0 / fps),
      tolerance_(tolerance_s),
      patience_(patience_s),
      cam_triggers_(cameras),
      expects_triggers_(cameras, false),
      first_fired_(cameras),
      skipped_(cameras),
      skips_passed_(cameras, 0),
      first_id_(cameras),
      last_raw_(cameras),
      unwrapped_(cameras, 0),
      latency_(cameras),
      dropped_(cameras, 0),
      reasons_(cameras),
      newest_(cameras, -1) {
  held_.resize(cameras);
  MUGEN_CHECK(cameras > 0 && fps > 0 && tolerance_s >= 0 && tolerance_s < 1.0 / fps, "sync",
              "invalid sync parameters (cameras " << cameras << ", fps " << fps << ", tolerance "
                                                  << tolerance_s << " s)");
}

void FrameSync::addTrigger(uint32_t index, double time_s) { triggers_[index] = time_s; }

void FrameSync::addCameraTrigger(size_t camera, uint32_t index, double time_s) {
  MUGEN_CHECK(camera < n_, "sync", "camera index " << camera << " out of range");
  cam_triggers_[camera][index] = time_s;
  if (!first_fired_[camera]) first_fired_[camera] = index;
}

void FrameSync::skipCameraTrigger(size_t camera, uint32_t index) {
  MUGEN_CHECK(camera < n_, "sync", "camera index " << camera << " out of range");
  if (closed_ || (last_ && index > *last_)) return;
  if (mode_ == SyncMode::kHardware) {
    auto& s = skipped_[camera];
    if (!s.empty() && s.back() >= index) return;  // ticks are skipped in order, each once
    s.push_back(index);
  }
  ++dropped_[camera];
  ++reasons_[camera].untriggered;
}

void FrameSync::restartTriggers(double time_s) {
  triggers_.clear();
  triggers_[0] = time_s;
}

void FrameSync::expectCameraTriggers(size_t camera) {
  MUGEN_CHECK(camera < n_, "sync", "camera index " << camera << " out of range");
  expects_triggers_[camera] = true;
}

void FrameSync::startAt(double time_s) { not_before_ = time_s; }

double FrameSync::nominal(uint32_t index) const {
  if (!triggers_.empty()) {
    auto it = triggers_.find(index);
    if (it != triggers_.end()) return it->second;
    // Between or beyond known triggers: step at the nominal rate from the nearest one before.
    auto after = triggers_.lower_bound(index);
    if (after == triggers_.begin()) return after->second - (after->first - index) * period_;
    auto before = std::prev(after);
    return before->second + (index - before->first) * period_;
  }
  return grid_origin_.value_or(0.0) + index * period_;
}

FrameSet FrameSync::emptySet(uint32_t index) const {
  FrameSet s;
  s.index = index;
  s.time_s = nominal(index);
  s.frames.resize(n_);
  return s;
}

std::optional<uint32_t> FrameSync::place(size_t c, const CameraFrame& f) {
  if (mode_ == SyncMode::kHardware) {
    // Trigger order from the device counters; host time only aligns each camera's first frame
    // with the first frame of the take, so a camera that missed the first pulse starts at set 1.
    // A camera fired by its own software trigger needs no guess: its first frame after its
    // first trigger of the take answers that trigger.
    const auto& own = cam_triggers_[c];
    if (expects_triggers_[c] && newest_[c] < 0 && (own.empty() || f.host_time_s < own.begin()->second)) {
      before_start_ = true;
      return std::nullopt;
    }
    if (!grid_origin_) grid_origin_ = f.host_time_s;
    if (not_before_ && !first_id_[c] && !expects_triggers_[c] && f.host_time_s < *grid_origin_ - 0.5 * period_) {
      before_start_ = true;  // the moment before set 0's: not the take's
      return std::nullopt;
    }
    // GigE Vision 1.x block ids are 16 bits and skip 0: unwrap them into a running counter.
    uint64_t id = f.frame_id;
    if (last_raw_[c]) {
      const uint64_t last = *last_raw_[c];
      if (id < last && last - id > 32768) id = unwrapped_[c] + (f.frame_id + 65535 - last);
      else if (id < last) return std::nullopt;
      else id = unwrapped_[c] + (f.frame_id - last);
    }
    last_raw_[c] = f.frame_id;
    unwrapped_[c] = id;
    if (!first_id_[c] && expects_triggers_[c]) {
      const uint64_t answered = *first_fired_[c];
      if (id < answered) return std::nullopt;
      first_id_[c] = id - answered;
    }
    if (!first_id_[c]) {
      const double steps = std::max(0.0, std::round((f.host_time_s - *grid_origin_) / period_));
      if (static_cast<double>(id) < steps) return std::nullopt;
      first_id_[c] = id - static_cast<uint64_t>(steps);
    }
    if (id < *first_id_[c]) return std::nullopt;
    uint64_t k = id - *first_id_[c];
    if (expects_triggers_[c]) {
      // The camera's n-th frame of the take answers its n-th fired trigger: step over the
      // triggers its thread never fired (the counter did not advance for them). Skips behind
      // a placed frame are folded into a count, as later frames come after them too.
      auto& skipped = skipped_[c];
      k += skips_passed_[c];
      size_t passed = 0;
      while (passed < skipped.size() && skipped[passed] <= k) {
        if (skipped[passed] > *first_fired_[c]) ++k;
        ++passed;
      }
      skips_passed_[c] += std::count_if(skipped.begin(), skipped.begin() + passed,
                                        [&](uint32_t s) { return s > *first_fired_[c]; });
      skipped.erase(skipped.begin(), skipped.begin() + passed);
    }
    if (k > UINT32_MAX) return std::nullopt;
    return static_cast<uint32_t>(k);
  }
  const auto& own = cam_triggers_[c];
  if (expects_triggers_[c] && newest_[c] < 0 && (own.empty() || f.host_time_s < own.begin()->second)) {
    before_start_ = true;
    return std::nullopt;
  }
  const bool triggered = !triggers_.empty() || !own.empty();
  if (!triggered && !grid_origin_) grid_origin_ = f.host_time_s;
  // A camera that answers only its own triggers is measured against the first it was fired
  // (set 0's, or a later one where its trigger thread was stalled past set 0).
  const double first_trigger =
      !own.empty() && (own.begin()->first == 0 || expects_triggers_[c]) ? own.begin()->second
      : !triggers_.empty() && triggers_.begin()->first == 0 ? triggers_.begin()->second : -1;
  // Frames that answer a trigger from before the take began are not the take's.
  if (first_trigger >= 0 && f.host_time_s < first_trigger) {
    before_start_ = true;
    return std::nullopt;
  }
  if (!latency_[c])
    latency_[c] = first_trigger >= 0 ? std::clamp(f.host_time_s - first_trigger, 0.0, tolerance_) : 0.0;
  const double early = earlySlack();
  const double t = f.host_time_s - *latency_[c];
  uint32_t idx = 0;
  double err = 0;
  if (!own.empty()) {
    // The newest of this camera's triggers that the frame can answer.
    auto it = own.rbegin();
    while (it != own.rend() && it->second > t + early) ++it;
    if (it == own.rend()) return std::nullopt;
    idx = it->first;
    err = t - it->second;
  } else {
    const double k = std::floor((t - nominal(0) + early) / period_);
    if (k < 0 && not_before_ && !triggered) {
      before_start_ = true;  // the moment before set 0's: not the take's
      return std::nullopt;
    }
    if (k < 0 || k > UINT32_MAX) return std::nullopt;
    idx = static_cast<uint32_t>(k);
    err = t - nominal(idx);
  }
  if (err < -early || err > tolerance_) return std::nullopt;
  if (triggered) {
    *latency_[c] = std::clamp(err < 0 ? *latency_[c] + err : *latency_[c] + 0.02 * err, 0.0, tolerance_);
  } else if (err < 0 && static_cast<int64_t>(idx) <= newest_[c] + 1) {
    // The grid's first frame was itself late: move the grid to the earlier frame, by at most
    // the early slack in all (a first frame later than that never looks early). Only a frame
    // that follows its camera's newest set counts: a frame that leaves a gap behind it is a
    // frame more than (period - slack) late that reads as early for the next set. Taking it as
    // a correction would move the grid early for good and eat the lateness margin of every
    // later frame of every camera (each such frame taken further, until frames of every camera
    // fall a set behind).
    const double step = std::max(err, -(early - grid_correction_));
    *grid_origin_ += step;
    grid_correction_ -= step;
  }
  return idx;
}

void FrameSync::push(size_t c, CameraFrame f) {
  MUGEN_CHECK(c < n_, "sync", "camera index " << c << " out of range");
  if (closed_) return;
  if (not_before_ && !grid_origin_ && triggers_.empty() && cam_triggers_[c].empty() && !expects_triggers_[c]) {
    if (f.host_time_s < *not_before_) return;  // from before the take
    if (f.host_time_s < *not_before_ + earlySlack()) {
      held_[c] = std::move(f);  // may still join set 0 once the grid starts
      return;
    }
    // This frame starts the grid; the other cameras' frames held until now are placed
    // against it (this camera's own is a period older: before set 0).
    held_[c].reset();
    pushPlaced(c, std::move(f));
    for (size_t h = 0; h < n_; ++h)
      if (held_[h]) {
        CameraFrame held = std::move(*held_[h]);
        held_[h].reset();
        pushPlaced(h, std::move(held));
      }
    return;
  }
  pushPlaced(c, std::move(f));
}

void FrameSync::pushPlaced(size_t c, CameraFrame f) {
  before_start_ = false;
  const auto idx = place(c, f);
  if (before_start_ || (idx && last_ && *idx > *last_)) return;
  if (!idx || *idx < next_emit_) {
    ++dropped_[c];
    ++(idx ? reasons_[c].late : reasons_[c].unplaced);
    return;
  }
  auto it = pending_.find(*idx);
  if (it == pending_.end()) {
    it = pending_.emplace(*idx, emptySet(*idx)).first;
    first_arrival_[*idx] = f.host_time_s;
  }
  if (it->second.frames[c]) {
    ++dropped_[c];
    ++reasons_[c].duplicate;
    return;
  }
  it->second.frames[c] = std::move(f);
  newest_[c] = std::max<int64_t>(newest_[c], *idx);
}

std::vector<FrameSet> FrameSync::poll(double now) {
  std::vector<FrameSet> out;
  for (;;) {
    const uint32_t k = next_emit_;
    if (last_ && k > *last_) break;
    auto it = pending_.find(k);
    const bool later_exists = !pending_.empty() && pending_.rbegin()->first > k;
    bool ready = it != pending_.end() && it->second.complete();
    if (!ready) {
      if (mode_ == SyncMode::kHardware) {
        bool all_past = true;
        for (size_t c = 0; c < n_; ++c) all_past = all_past && newest_[c] > static_cast<int64_t>(k);
        const auto fa = first_arrival_.find(k);
        ready = all_past || (fa != first_arrival_.end() && now > fa->second + patience_) ||
                (it == pending_.end() && later_exists && now > first_arrival_.begin()->second + patience_);
      } else {
        const bool exists = it != pending_.end() || triggers_.count(k) || later_exists;
        const bool started = !triggers_.empty() || grid_origin_;
        ready = started && exists && now > nominal(k) + patience_;
      }
    }
    if (!ready) break;
    if (it == pending_.end()) {
      out.push_back(emptySet(k));
    } else {
      out.push_back(std::move(it->second));
      pending_.erase(it);
    }
    first_arrival_.erase(k);
    triggers_.erase(triggers_.begin(), triggers_.lower_bound(k > 0 ? k - 1 : 0));
    for (auto& own : cam_triggers_) own.erase(own.begin(), own.lower_bound(k > 0 ? k - 1 : 0));
    ++next_emit_;
  }
  return out;
}

std::vector<FrameSet> FrameSync::flush() {
  closed_ = true;
  std::vector<FrameSet> out;
  if (pending_.empty() && !last_) return out;
  uint32_t last = pending_.empty() ? 0 : pending_.rbegin()->first;
  if (last_) last = *last_;
  if (pending_.empty() && next_emit_ > last) return out;
  for (uint32_t k = next_emit_; k <= last; ++k) {
    auto it = pending_.find(k);
    if (it != pending_.end())
      out.push_back(std::move(it->second));
    else
      out.push_back(emptySet(k));
  }
  pending_.clear();
  first_arrival_.clear();
  next_emit_ = last + 1;
  return out;
}

}  // namespace mugen::capture
