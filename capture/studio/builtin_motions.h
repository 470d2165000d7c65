// The built-in humanoid's procedural motions: each a looping function of time giving every
// joint's rotation relative to the rest A-pose (in the actor's frame axes: X to its left, -Y
// forward, Z up) and an offset of the pelvis.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <string>
#include <vector>

#include "capture/studio/builtin_body.h"

namespace mugen::studio::builtin {

struct Pose {
  std::array<Eigen::Quaterniond, kJointCount> rotation;  // local, identity at rest
  Eigen::Vector3d root_offset = Eigen::Vector3d::Zero();  // pelvis translation, metres
  Pose() { rotation.fill(Eigen::Quaterniond::Identity()); }
};

struct Motion {
  std::string name;
  double duration_s = 0;
  // t in [0, duration); the body's leg lengths keep the feet planted in squats.
  Pose (*at)(double t, const Body& body) = nullptr;
};

// idle, walk, wave, jump, crouch.
const std::vector<Motion>& motions();

}  // namespace mugen::studio::builtin
