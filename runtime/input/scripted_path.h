// Scripted stylus paths for the demo and tests: a Hydra report stream (real 52-byte reports,
// so a replay goes through the same parser as the device) that moves the stylus tip through
// world-space keyframes, linearly between them, at the Hydra's report rate.
#pragma once

#include <Eigen/Geometry>
#include <vector>

#include "runtime/input/input_config.h"
#include "runtime/input/replay.h"

namespace mugen::runtime::input {

struct PathKey {
  double t_s = 0;
  Eigen::Vector3d tip_world = Eigen::Vector3d::Zero();
};

constexpr double kHydraReportHz = 250;

// Throws mugen::Error for fewer than one key, times out of order, or a tip the Hydra's int16
// millimetres cannot express in the configured device frame.
Recording hydraPath(const std::vector<PathKey>& keys, const InputConfig& config,
                    double rate_hz = kHydraReportHz);

}  // namespace mugen::runtime::input
