// What a visitor saw, computed from the displayed content frames (docs/runtime.md, "Experience
// report"): how much of it was captured motion rather than in-betweens, how long the captured
// stretches lasted, how much of each clip was shown, how often and how far the body turned in
// transitions, and how fast the skeleton moved inside transitions against the clips' own speed.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <vector>

#include "core/graph.h"
#include "core/skeleton.h"
#include "runtime/player/player.h"

namespace mugen::runtime {

class Experience {
 public:
  explicit Experience(const MotionGraph& graph);

  // One displayed content frame, in display order, with its skeleton (may be null or empty).
  void add(const ContentFrame& f, const Skeleton* skeleton);
  nlohmann::json report() const;

 private:
  void endStretch();

  const MotionGraph& graph_;
  double fps_ = 30;
  uint64_t frames_ = 0, captured_ = 0, transitions_ = 0;
  std::vector<std::vector<uint8_t>> shown_;
  // Captured stretches: runs of consecutive frames of one clip.
  std::vector<uint64_t> stretches_;
  uint64_t run_ = 0;
  bool have_prev_ = false;
  ContentFrame prev_;
  std::vector<Eigen::Vector3f> prev_points_;
  double prev_yaw_ = 0;
  double turn_start_yaw_ = 0;
  bool in_transition_ = false;
  double max_turn_rad_ = 0;
  int max_turn_transition_ = -1;
  std::vector<double> clip_speeds_;  // m/s, steps inside a clip
  double max_transition_speed_ = 0;  // m/s, steps into, inside or out of a transition
  int max_speed_transition_ = -1;
};

// Mean distance from each point to the nearest point of the other set, both ways (metres).
double meanNearestDistance(const std::vector<Eigen::Vector3f>& a, const std::vector<Eigen::Vector3f>& b);

}  // namespace mugen::runtime
