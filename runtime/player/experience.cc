#include "runtime/player/experience.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace mugen::runtime {

namespace {

constexpr size_t kMaxPoints = 256;  // skeleton points compared per frame (evenly subsampled)

double yawOf(const Eigen::Isometry3d& m) { return std::atan2(m.linear()(1, 0), m.linear()(0, 0)); }

double wrapAngle(double a) {
  while (a > M_PI) a -= 2 * M_PI;
  while (a < -M_PI) a += 2 * M_PI;
  return a;
}

std::vector<Eigen::Vector3f> worldPoints(const Skeleton& s, const Eigen::Isometry3d& world_from_content) {
  size_t n = 0;
  for (const SkeletonPart& p : s.parts) n += p.points.size();
  const size_t stride = std::max<size_t>(1, (n + kMaxPoints - 1) / kMaxPoints);
  const Eigen::Isometry3f m = world_from_content.cast<float>();
  std::vector<Eigen::Vector3f> out;
  size_t i = 0;
  for (const SkeletonPart& p : s.parts)
    for (const Eigen::Vector3f& q : p.points)
      if (i++ % stride == 0) out.push_back(m * q);
  return out;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (v[hi] - v[lo]) * (pos - static_cast<double>(lo));
}

}  // namespace

double meanNearestDistance(const std::vector<Eigen::Vector3f>& a, const std::vector<Eigen::Vector3f>& b) {
  if (a.empty() || b.empty()) return 0;
  auto oneWay = [](const std::vector<Eigen::Vector3f>& from, const std::vector<Eigen::Vector3f>& to) {
    double s = 0;
    for (const auto& p : from) {
      float best = std::numeric_limits<float>::max();
      for (const auto& q : to) best = std::min(best, (p - q).squaredNorm());
      s += std::sqrt(best);
    }
    return s / static_cast<double>(from.size());
  };
  return 0.5 * (oneWay(a, b) + oneWay(b, a));
}

Experience::Experience(const MotionGraph& graph) : graph_(graph) {
  if (!graph.clips.empty()) fps_ = graph.clips.front().fps;
  shown_.resize(graph.clips.size());
  for (size_t c = 0; c < graph.clips.size(); ++c) shown_[c].assign(graph.clips[c].frames, 0);
}

void Experience::endStretch() {
  if (run_ > 0) stretches_.push_back(run_);
  run_ = 0;
}

void Experience::add(const ContentFrame& f, const Skeleton* skeleton) {
  ++frames_;
  const double yaw = yawOf(f.world_from_content);
  const bool in_clip = f.clip >= 0 && f.transition < 0;
  const bool continues = have_prev_ && in_clip && prev_.clip == f.clip && prev_.transition < 0 &&
                         f.frame == prev_.frame + 1;
  // Transitions: entering an in-between clip, or a cut from one clip frame to a non-adjacent one.
  if (f.transition >= 0 && !in_transition_) {
    ++transitions_;
    in_transition_ = true;
    turn_start_yaw_ = have_prev_ ? prev_yaw_ : yaw;
    endStretch();
  }
  if (in_clip) {
    const bool cut = have_prev_ && !in_transition_ && !continues;
    if (cut) {
      ++transitions_;
      turn_start_yaw_ = prev_yaw_;
    }
    if (in_transition_ || cut) {
      const double turn = std::abs(wrapAngle(yaw - turn_start_yaw_));
      if (turn > max_turn_rad_) {
        max_turn_rad_ = turn;
        max_turn_transition_ = in_transition_ ? prev_.transition : -1;
      }
      in_transition_ = false;
      endStretch();
    }
    ++captured_;
    ++run_;
    if (static_cast<size_t>(f.clip) < shown_.size() && f.frame < shown_[f.clip].size()) shown_[f.clip][f.frame] = 1;
  }
  std::vector<Eigen::Vector3f> points;
  if (skeleton) points = worldPoints(*skeleton, f.world_from_content);
  if (have_prev_ && !points.empty() && !prev_points_.empty()) {
    const double speed = meanNearestDistance(prev_points_, points) * fps_;
    if (continues) {
      clip_speeds_.push_back(speed);
    } else if (speed > max_transition_speed_) {
      max_transition_speed_ = speed;
      max_speed_transition_ = f.transition >= 0 ? f.transition : prev_.transition;
    }
  }
  prev_points_ = std::move(points);
  prev_ = f;
  prev_yaw_ = yaw;
  have_prev_ = true;
}

nlohmann::json Experience::report() const {
  std::vector<uint64_t> stretches = stretches_;
  if (stretches.empty() && run_ > 0) stretches.push_back(run_);  // only the open one: count it
  double mean = 0, shortest = 0;
  if (!stretches.empty()) {
    uint64_t sum = 0, lo = stretches.front();
    for (uint64_t s : stretches) {
      sum += s;
      lo = std::min(lo, s);
    }
    mean = static_cast<double>(sum) / static_cast<double>(stretches.size()) / fps_;
    shortest = static_cast<double>(lo) / fps_;
  }
  nlohmann::json share = nlohmann::json::object();
  double least_share = 1;
  for (size_t c = 0; c < graph_.clips.size(); ++c) {
    size_t n = 0;
    for (uint8_t x : shown_[c]) n += x;
    const double s = shown_[c].empty() ? 0 : static_cast<double>(n) / static_cast<double>(shown_[c].size());
    share[graph_.clips[c].name] = s;
    least_share = std::min(least_share, s);
  }
  const double minutes = static_cast<double>(frames_) / fps_ / 60.0;
  const double clip_p99 = percentile(clip_speeds_, 0.99);
  return {{"content_frames", frames_},
          {"content_s", static_cast<double>(frames_) / fps_},
          {"captured_share", frames_ ? static_cast<double>(captured_) / static_cast<double>(frames_) : 0.0},
          {"captured_stretches",
           {{"count", stretches.size()}, {"mean_s", mean}, {"shortest_s", shortest},
            {"completed", stretches_.size()}}},
          {"clip_frames_shown_share", share},
          {"least_clip_share", least_share},
          {"transitions", transitions_},
          {"transitions_per_minute", minutes > 0 ? static_cast<double>(transitions_) / minutes : 0.0},
          {"largest_turn_deg", max_turn_rad_ * 180.0 / M_PI},
          {"largest_turn_transition", max_turn_transition_},
          {"pop",
           {{"figure", clip_p99 > 0 ? max_transition_speed_ / clip_p99 : 0.0},
            {"transition_speed_max_mps", max_transition_speed_},
            {"clip_speed_p99_mps", clip_p99},
            {"transition", max_speed_transition_}}}};
}

}  // namespace mugen::runtime
