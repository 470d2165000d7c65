// The runtime config's "input" and "touch" sections (docs/input.md): which device, where it is
// in the world, the stylus tip, and what touching the avatar does.
#pragma once

#include <Eigen/Geometry>
#include <map>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "runtime/input/device.h"
#include "runtime/input/glove/glove.h"
#include "runtime/input/pen/pen.h"

namespace mugen::runtime::input {

struct InputConfig {
  DeviceKind device = DeviceKind::kHydra;
  std::vector<UsbId> extra_ids;  // besides knownIds(device)
  // Maps the device's own frame (metres) into the world. Hydra: the base station's frame;
  // pen: the tablet's active area (x, y in metres, z = 0); spacemouse: the cursor's origin.
  Eigen::Isometry3d world_from_device = Eigen::Isometry3d::Identity();
  // Stylus tip in the controller's frame (metres): the Hydra reports the controller's centre.
  Eigen::Vector3d tip_offset = Eigen::Vector3d::Zero();
  int hydra_controller = 0;               // which of the two controllers is the stylus
  pen::Layout pen_layout;
  Eigen::Vector2d pen_area_m{0.30, 0.20};  // active area; y grows away from the tablet's top
  double spacemouse_speed_mps = 0.5;       // cursor speed at full deflection
  double spacemouse_report_hz = 60;        // the puck's report rate (integration step)
  glove::Calibration glove_calibration;
  double reconnect_interval_s = 1.0;
};

struct TouchRule {
  std::string part;  // body part name or "any"
  std::string clip;  // motion to switch to
};

struct TouchConfig {
  double radius_m = 0.05;          // touch when the tip comes closer than this
  double release_radius_m = 0.08;  // and release only beyond this (hysteresis)
  // The performer's facing in content coordinates (for left/right); +Z is up.
  Eigen::Vector3d facing = Eigen::Vector3d(0, -1, 0);
  std::vector<TouchRule> rules;
  // The clip a rule names for `part` ("" when none applies); a specific part beats "any".
  std::string clipFor(const std::string& part) const;
};

struct InteractionConfig {
  InputConfig input;
  TouchConfig touch;
};

// Reads the "input" and "touch" sections of a runtime config; defaults where absent. Throws
// mugen::Error naming the file and field.
InteractionConfig loadInteractionConfig(const std::string& path);
InteractionConfig interactionConfigFromJson(const nlohmann::json& j, const std::string& where);

}  // namespace mugen::runtime::input
