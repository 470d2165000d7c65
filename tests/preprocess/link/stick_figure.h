// A procedural articulated stick figure for the linking tests and benchmark: six parts (spine,
// head, two arms, two legs) joined at the pelvis and the chest, sampled every centimetre like a
// thinned voxel skeleton, moving through idle, walk, wave, jump and crouch. Header-only so that
// the benchmark programs can use it too.
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "core/skeleton.h"
#include "preprocess/link/search.h"

namespace mugen::test {

enum class Motion { kIdle, kWalk, kWave, kJump, kCrouch };

inline const char* motionName(Motion m) {
  switch (m) {
    case Motion::kIdle: return "idle";
    case Motion::kWalk: return "walk";
    case Motion::kWave: return "wave";
    case Motion::kJump: return "jump";
    case Motion::kCrouch: return "crouch";
  }
  return "?";
}

struct StickParams {
  Motion motion = Motion::kIdle;
  double fps = 30;
  double tempo = 1;      // speed of the motion
  double amplitude = 1;  // size of the motion
  double yaw = 0;        // heading about +Z, radians (the figure faces +X at 0)
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  double phase = 0;      // seconds added to the clock
  double spacing = 0.01; // metres between skeleton points
  double noise = 0;      // standard deviation of the point jitter, metres
  unsigned seed = 1;
};

namespace detail {

inline Eigen::Vector3d dirPitchAbduct(double pitch, double abduct) {
  // Straight down, swung forward (+X) by pitch, then out to the side (+Y) by abduct.
  const Eigen::Vector3d down(std::sin(pitch), 0, -std::cos(pitch));
  return Eigen::AngleAxisd(abduct, Eigen::Vector3d::UnitX()) * down;
}

struct Pose {
  double lean = 0, drop = 0, lift = 0, forward = 0;
  double hip[2] = {0, 0}, knee[2] = {0, 0};
  double sh_pitch[2] = {0.05, 0.05}, sh_abd[2] = {0.12, 0.12}, elbow[2] = {0.15, 0.15};
};

inline Pose pose(const StickParams& p, double t) {
  constexpr double kPi = std::numbers::pi;
  const double A = p.amplitude;
  t = t * p.tempo + p.phase;
  Pose q;
  switch (p.motion) {
    case Motion::kIdle: {
      const double s = std::sin(2 * kPi * 0.3 * t);
      q.lean = 0.04 * A * s;
      for (int k = 0; k < 2; ++k) {
        q.sh_pitch[k] = 0.06 * A * std::sin(2 * kPi * 0.3 * t + k);
        q.elbow[k] = 0.2 + 0.05 * A * s;
      }
      q.hip[0] = 0.03 * A * s;
      q.hip[1] = -0.03 * A * s;
      break;
    }
    case Motion::kWalk: {
      const double w = 2 * kPi * 0.9 * t;
      for (int k = 0; k < 2; ++k) {
        const double sgn = k == 0 ? 1 : -1;
        q.hip[k] = 0.42 * A * sgn * std::sin(w);
        q.knee[k] = 0.15 + 0.5 * A * std::max(0.0, sgn * std::sin(w + 1.2));
        q.sh_pitch[k] = -0.35 * A * sgn * std::sin(w);
        q.elbow[k] = 0.3 + 0.2 * A * std::max(0.0, -sgn * std::sin(w));
      }
      q.lean = 0.06;
      q.forward = 1.1 * A * t;
      q.lift = 0.02 * A * std::abs(std::sin(w));
      break;
    }
    case Motion::kWave: {
      const double w = 2 * kPi * 1.4 * t;
      q.sh_abd[1] = -(2.3 + 0.2 * A * std::sin(0.5 * w));
      q.sh_pitch[1] = 0.2;
      q.elbow[1] = 0.6 + 0.5 * A * std::sin(w);
      q.sh_pitch[0] = 0.05;
      q.lean = -0.03;
      break;
    }
    case Motion::kJump: {
      const double s = std::fmod(t / 1.2, 1.0);
      double crouch = 0, air = 0;
      if (s < 0.35) crouch = std::sin(kPi * s / 0.35 * 0.5);
      else if (s < 0.65) air = std::sin(kPi * (s - 0.35) / 0.3), crouch = 1 - (s - 0.35) / 0.3;
      else crouch = 0.6 * std::sin(kPi * (s - 0.65) / 0.35);
      crouch = std::clamp(crouch, 0.0, 1.0);
      for (int k = 0; k < 2; ++k) {
        q.hip[k] = 0.7 * A * crouch;
        q.knee[k] = 1.3 * A * crouch;
        q.sh_pitch[k] = air > 0 ? 2.4 * air : -0.6 * crouch;
        q.elbow[k] = 0.2;
      }
      q.lean = 0.35 * A * crouch;
      q.lift = 0.35 * A * air;
      break;
    }
    case Motion::kCrouch: {
      const double d = 0.5 * (1 - std::cos(2 * kPi * 0.5 * t)) * A;
      for (int k = 0; k < 2; ++k) {
        q.hip[k] = 1.0 * d;
        q.knee[k] = 1.8 * d;
        q.sh_pitch[k] = 1.1 * d;
        q.elbow[k] = 0.2 + 0.3 * d;
      }
      q.lean = 0.45 * d;
      break;
    }
  }
  return q;
}

inline void addSegmentPoints(std::vector<Eigen::Vector3f>& out, const Eigen::Vector3d& a,
                             const Eigen::Vector3d& b, double spacing, bool include_start) {
  const double len = (b - a).norm();
  const int n = std::max(1, static_cast<int>(std::ceil(len / spacing)));
  for (int k = include_start ? 0 : 1; k <= n; ++k) out.push_back((a + (b - a) * (double(k) / n)).cast<float>());
}

}  // namespace detail

// The skeleton at time t (seconds).
inline Skeleton stickFigure(const StickParams& p, double t, unsigned frame_seed = 0) {
  using Eigen::Vector3d;
  const detail::Pose q = detail::pose(p, t);
  constexpr double kThigh = 0.45, kShin = 0.43, kAnkle = 0.07, kFoot = 0.15;
  double leg_height = 0;
  for (int k = 0; k < 2; ++k)
    leg_height = std::max(leg_height, kThigh * std::cos(q.hip[k]) + kShin * std::cos(q.hip[k] - q.knee[k]) + kAnkle);
  const Eigen::Matrix3d lean(Eigen::AngleAxisd(q.lean, Vector3d::UnitY()));
  const Vector3d pelvis(0, 0, leg_height + q.lift);
  const Vector3d chest = pelvis + lean * Vector3d(0, 0, 0.45);
  const Vector3d head = chest + lean * Vector3d(0, 0, 0.30);
  std::vector<std::vector<Vector3d>> chains;
  chains.push_back({pelvis, chest});
  chains.push_back({chest, head});
  for (int k = 0; k < 2; ++k) {
    const double side = k == 0 ? 1 : -1;
    const Vector3d shoulder = chest + lean * Vector3d(0, 0.18 * side, -0.04);
    const Vector3d upper = detail::dirPitchAbduct(q.sh_pitch[k], q.sh_abd[k] * side);
    const Vector3d lower = detail::dirPitchAbduct(q.sh_pitch[k] + q.elbow[k], q.sh_abd[k] * side);
    const Vector3d elbow = shoulder + 0.30 * upper;
    chains.push_back({chest, shoulder, elbow, elbow + 0.35 * lower});
  }
  for (int k = 0; k < 2; ++k) {
    const double side = k == 0 ? 1 : -1;
    const Vector3d hip = pelvis + Vector3d(0, 0.10 * side, -0.03);
    const Vector3d knee = hip + kThigh * detail::dirPitchAbduct(q.hip[k], 0);
    const Vector3d ankle = knee + kShin * detail::dirPitchAbduct(q.hip[k] - q.knee[k], 0);
    const Vector3d heel = ankle - Vector3d(0, 0, kAnkle);
    chains.push_back({pelvis, hip, knee, ankle, heel, heel + Vector3d(kFoot, 0, 0)});
  }
  const Eigen::Matrix3d yaw(Eigen::AngleAxisd(p.yaw, Vector3d::UnitZ()));
  const Vector3d origin = p.position + yaw * Vector3d(q.forward, 0, 0);

  std::mt19937 rng(p.seed * 7919u + frame_seed);
  std::normal_distribution<double> jitter(0, 1);
  Skeleton s;
  // Nodes: 0 pelvis, 1 chest (junctions), then the endpoints head, hands, toes.
  const auto world = [&](const Vector3d& b) { return Vector3d(origin + yaw * b); };
  s.nodes.push_back({world(pelvis).cast<float>(), SkeletonNode::Kind::kJunction});
  s.nodes.push_back({world(chest).cast<float>(), SkeletonNode::Kind::kJunction});
  const int start_nodes[6] = {0, 1, 1, 1, 0, 0};
  for (size_t c = 0; c < chains.size(); ++c) {
    SkeletonPart part;
    for (size_t k = 0; k + 1 < chains[c].size(); ++k)
      detail::addSegmentPoints(part.points, world(chains[c][k]), world(chains[c][k + 1]), p.spacing, k == 0);
    if (p.noise > 0)
      for (size_t k = 1; k + 1 < part.points.size(); ++k)
        part.points[k] += Vector3d(jitter(rng), jitter(rng), jitter(rng)).cast<float>() * static_cast<float>(p.noise);
    part.start_node = start_nodes[c];
    if (c == 0) {
      part.end_node = 1;
    } else {
      part.end_node = static_cast<int>(s.nodes.size());
      s.nodes.push_back({part.points.back(), SkeletonNode::Kind::kEndpoint});
    }
    s.parts.push_back(std::move(part));
  }
  // Each part starts at the end nearer the centroid.
  Eigen::Vector3f g = Eigen::Vector3f::Zero();
  size_t n = 0;
  for (const auto& part : s.parts)
    for (const auto& pt : part.points) g += pt, ++n;
  g /= static_cast<float>(n);
  for (auto& part : s.parts)
    if ((part.points.back() - g).norm() < (part.points.front() - g).norm()) {
      std::reverse(part.points.begin(), part.points.end());
      std::swap(part.start_node, part.end_node);
    }
  return s;
}

inline link::ClipSkeletons stickClip(const std::string& name, const StickParams& p, int frames,
                                     int first_frame = 0) {
  link::ClipSkeletons c;
  c.name = name;
  c.fps = p.fps;
  for (int f = first_frame; f < first_frame + frames; ++f)
    c.frames.push_back(stickFigure(p, f / p.fps, static_cast<unsigned>(f)));
  return c;
}

// The skeleton turned by `yaw` about the vertical through `pivot`.
inline Skeleton turned(const Skeleton& s, double yaw, const Eigen::Vector3f& pivot = Eigen::Vector3f::Zero()) {
  const Eigen::Matrix3f r(Eigen::AngleAxisf(static_cast<float>(yaw), Eigen::Vector3f::UnitZ()));
  Skeleton o = s;
  for (auto& n : o.nodes) n.position = r * (n.position - pivot) + pivot;
  for (auto& part : o.parts)
    for (auto& p : part.points) p = r * (p - pivot) + pivot;
  return o;
}

}  // namespace mugen::test
