// Turns a device's reports into a stylus tip in the world, whatever the profile: the Hydra's
// chosen controller (pose * tip offset), the pen's position on its tablet, or a cursor moved by
// the SpaceMouse. A glove has no position: its finger flexions are kept for the log.
// Every report is parsed by its profile's one parse function; rejected ones are counted.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <optional>

#include "runtime/input/input_config.h"
#include "runtime/input/report_source.h"

namespace mugen::runtime::input {

class Stylus {
 public:
  explicit Stylus(const InputConfig& config);

  // True when the report was a valid report of the device.
  bool feed(const TimedReport& r);

  // The tip in the world, when the device has reported one (the pen only while in range).
  std::optional<Eigen::Vector3d> tipWorld() const { return tip_world_; }
  double lastAcceptedTime() const { return last_t_; }
  uint64_t accepted() const { return accepted_; }
  uint64_t rejected() const { return rejected_; }
  const std::array<double, 5>& fingers() const { return fingers_; }

 private:
  InputConfig config_;
  std::optional<Eigen::Vector3d> tip_world_;
  Eigen::Vector3d cursor_device_ = Eigen::Vector3d::Zero();  // spacemouse
  std::array<double, 5> fingers_{};
  double last_t_ = 0;
  uint64_t accepted_ = 0, rejected_ = 0;
};

}  // namespace mugen::runtime::input
