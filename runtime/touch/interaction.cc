#include "runtime/touch/interaction.h"

#include <spdlog/spdlog.h>

namespace mugen::runtime::touch {

Interaction::Interaction(const input::InteractionConfig& config, std::unique_ptr<input::ReportSource> source)
    : config_(config), source_(std::move(source)), stylus_(config.input), detector_(config.touch) {}

void Interaction::update(Playback& playback, double now_s) {
  batch_.clear();
  source_->poll(now_s, batch_);
  const std::string status = source_->status();
  if (status != last_status_) {
    playback.log().write(now_s, "input_status", {{"device", input::deviceKindName(source_->device())},
                                                 {"status", status}});
    last_status_ = status;
  }
  if (batch_.empty()) return;
  const Clock::time_point arrival = Clock::now();
  for (const input::TimedReport& r : batch_) stylus_.feed(r);
  const auto tip = stylus_.tipWorld();
  if (!tip) return;
  const Eigen::Isometry3d wfc = have_frame_ ? world_from_content_ : playback.player().current().world_from_content;
  const std::optional<TouchEvent> e = detector_.update(*tip, playback.currentFrame(), wfc);
  if (!e) return;
  const double t = now_s;
  if (e->kind == TouchEvent::Kind::kEnd) {
    playback.log().write(t, "touch_end", {{"distance_m", e->distance_m}});
    return;
  }
  TouchRecord rec;
  rec.t_s = t;
  rec.part = e->part;
  rec.clip = config_.touch.clipFor(e->part);
  rec.display_index = last_display_;
  nlohmann::json fields = {{"part", rec.part},
                           {"distance_m", e->distance_m},
                           {"tip", {e->tip_world.x(), e->tip_world.y(), e->tip_world.z()}},
                           {"clip", rec.clip}};
  playback.log().write(t, "touch", fields);
  spdlog::info("touch: {} ({:.3f} m){}", rec.part, e->distance_m, rec.clip.empty() ? "" : " -> " + rec.clip);
  if (!rec.clip.empty()) {
    if (playback.graph().clipIndex(rec.clip) < 0) {
      spdlog::warn("touch rule names motion '{}' that the graph lacks", rec.clip);
    } else {
      rec.predicted_wait = playback.requestMotion(rec.clip, "touch:" + rec.part);
      if (rec.predicted_wait >= 0) {
        pending_first_ = touches_.size();
        pending_motion_ = touches_.size();
        pending_clip_ = playback.graph().clipIndex(rec.clip);
        arrival_ = arrival;
      }
    }
  }
  touches_.push_back(rec);
}

void Interaction::afterStep(const DisplayFrame& d) {
  world_from_content_ = d.shown.world_from_content;
  have_frame_ = true;
  last_display_ = d.index;
  if (pending_first_) {
    // The request steers the very next content step, so the first frame displayed after it is
    // on the path to the new motion.
    touches_[*pending_first_].latency_ms =
        std::chrono::duration<double, std::milli>(Clock::now() - arrival_).count();
    pending_first_.reset();
  }
  if (pending_motion_ && d.shown.clip == pending_clip_ && d.shown.transition < 0) {
    TouchRecord& r = touches_[*pending_motion_];
    r.frames_to_motion = static_cast<int64_t>(d.index - r.display_index);
    pending_motion_.reset();
  }
}

nlohmann::json Interaction::report() const {
  nlohmann::json t = nlohmann::json::array();
  for (const TouchRecord& r : touches_)
    t.push_back({{"t_s", r.t_s}, {"part", r.part}, {"clip", r.clip}, {"predicted_wait", r.predicted_wait},
                 {"latency_ms", r.latency_ms}, {"frames_to_motion", r.frames_to_motion}});
  return {{"device", input::deviceKindName(source_->device())},
          {"status", source_->status()},
          {"reports_accepted", stylus_.accepted()},
          {"reports_rejected", stylus_.rejected()},
          {"surface_builds", detector_.surfaceBuilds()},
          {"touches", t}};
}

}  // namespace mugen::runtime::touch
