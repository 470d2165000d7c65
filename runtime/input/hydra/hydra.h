// Razer Hydra (VID 0x1532, PID 0x0300): a base station tracking two controllers magnetically.
// Interface 0 sends 52-byte input reports once in motion mode; interface 1 takes the 91-byte
// feature report (report id 0 + 90 bytes) that switches it from gamepad into motion mode.
// Layout facts from the public Monado and VRPN drivers; see docs/input.md.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <optional>
#include <vector>

namespace mugen::runtime::input::hydra {

constexpr uint16_t kVendorId = 0x1532;
constexpr uint16_t kProductId = 0x0300;
constexpr int kDataInterface = 0;
constexpr int kCommandInterface = 1;

constexpr size_t kReportSize = 52;
constexpr size_t kSequenceOffset = 7;                      // uint8, +1 per report
constexpr std::array<size_t, 2> kControllerOffset = {8, 30};
// Within a controller block (22 bytes):
constexpr size_t kPositionOffset = 0;     // 3 x int16 LE, millimetres, device axes x, y, z
constexpr size_t kQuaternionOffset = 6;   // 4 x int16 LE, w x y z, scaled by 1/32768
constexpr size_t kButtonsOffset = 14;     // uint8 bit mask (kButton*)
constexpr size_t kJoystickOffset = 15;    // 2 x int16 LE, x y, scaled by 1/32768
constexpr size_t kTriggerOffset = 19;     // uint8, 0..255
constexpr double kQuaternionScale = 1.0 / 32768.0;

// The button bits are not in label order (a quirk of the device).
constexpr uint8_t kButtonBumper = 1 << 0;
constexpr uint8_t kButton3 = 1 << 1;
constexpr uint8_t kButton1 = 1 << 2;
constexpr uint8_t kButton2 = 1 << 3;
constexpr uint8_t kButton4 = 1 << 4;
constexpr uint8_t kButtonMiddle = 1 << 5;
constexpr uint8_t kButtonJoystick = 1 << 6;

// Feature report: motion mode sets byte 6 = 0x01, 8 = 0x04, 9 = 0x03, 89 = 0x06 (gamepad mode:
// 9 = 0x00, 89 = 0x05); every other byte is zero. Byte 0 is the report id.
constexpr size_t kFeatureReportSize = 91;
std::vector<uint8_t> motionModeFeatureReport();
std::vector<uint8_t> gamepadModeFeatureReport();

struct Controller {
  Eigen::Vector3d position_mm = Eigen::Vector3d::Zero();  // device frame
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  // device_from_controller
  uint8_t buttons = 0;
  Eigen::Vector2d joystick = Eigen::Vector2d::Zero();  // [-1, 1]
  double trigger = 0;                                  // [0, 1]
};

struct Report {
  uint8_t sequence = 0;
  std::array<Controller, 2> controllers;
};

// nullopt when the report is not a motion report: wrong length, or a quaternion that is not
// near unit length (gamepad-mode and garbage reports fail this).
std::optional<Report> parse(const uint8_t* data, size_t size);

// The inverse, for scripted paths and tests: real 52-byte reports (values rounded to the
// wire's integer units).
std::vector<uint8_t> encode(const Report& r);

}  // namespace mugen::runtime::input::hydra
