// A data glove as a generic HID joystick-class device: one input report (id 1) with five
// uint16 LE axes, thumb to little finger, each a finger's flexion (0 open, 65535 fully bent),
// as 5DT-style USB gloves and microcontroller glove builds present themselves. Per-finger
// calibration (raw open / bent values) comes from the config.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

namespace mugen::runtime::input::glove {

constexpr uint8_t kReportId = 1;
constexpr size_t kFingers = 5;
constexpr size_t kFlexOffset = 1;   // 5 x uint16 LE
constexpr size_t kReportSize = 1 + 2 * kFingers;

struct Calibration {
  std::array<uint16_t, kFingers> open{0, 0, 0, 0, 0};
  std::array<uint16_t, kFingers> bent{65535, 65535, 65535, 65535, 65535};
};

struct Report {
  std::array<double, kFingers> flexion{};  // [0, 1] after calibration, thumb first
  std::array<uint16_t, kFingers> raw{};
};

std::optional<Report> parse(const uint8_t* data, size_t size, const Calibration& cal = {});
std::vector<uint8_t> encode(const std::array<uint16_t, kFingers>& raw);

}  // namespace mugen::runtime::input::glove
