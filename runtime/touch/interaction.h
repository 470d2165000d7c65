// Glues input to playback, once per display frame: poll the source, feed the stylus, test the
// tip against the displayed frame's surface, turn touches into motion requests by the rule
// table, log it all, and measure the latency from the report's arrival to the first frame
// displayed on the path to the new motion.
#pragma once

#include <chrono>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "runtime/input/input_config.h"
#include "runtime/input/report_source.h"
#include "runtime/input/stylus.h"
#include "runtime/playback.h"
#include "runtime/touch/touch_detector.h"

namespace mugen::runtime::touch {

struct TouchRecord {
  double t_s = 0;          // content time of the touch
  std::string part, clip;  // clip empty: no rule applied
  int32_t predicted_wait = -1;
  uint64_t display_index = 0;  // display frame on which the touch was detected
  double latency_ms = -1;      // report arrival (wall clock) to the first frame on the path
  int64_t frames_to_motion = -1;  // display frames until the target clip is shown
};

class Interaction {
 public:
  Interaction(const input::InteractionConfig& config, std::unique_ptr<input::ReportSource> source);

  // Before Playback::step(): takes the reports that arrived by `now_s` (the source's clock).
  void update(Playback& playback, double now_s);
  // After Playback::step(): latency bookkeeping for pending touches.
  void afterStep(const DisplayFrame& d);

  const std::vector<TouchRecord>& touches() const { return touches_; }
  const input::Stylus& stylus() const { return stylus_; }
  nlohmann::json report() const;

 private:
  using Clock = std::chrono::steady_clock;
  input::InteractionConfig config_;
  std::unique_ptr<input::ReportSource> source_;
  input::Stylus stylus_;
  TouchDetector detector_;
  std::vector<input::TimedReport> batch_;
  std::vector<TouchRecord> touches_;
  std::string last_status_;
  Eigen::Isometry3d world_from_content_ = Eigen::Isometry3d::Identity();
  bool have_frame_ = false;
  uint64_t last_display_ = 0;
  // The touch waiting for its first frame on the path / for its motion to show.
  std::optional<size_t> pending_first_, pending_motion_;
  int pending_clip_ = -1;
  Clock::time_point arrival_;
};

}  // namespace mugen::runtime::touch
