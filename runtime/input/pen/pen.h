// A generic HID pen digitizer (usage page 0x0D, usage 0x02 Pen) in the common fixed layout that
// Windows-compatible tablets report: report id, a status byte (tip switch, barrel, eraser,
// invert, in range), x and y as uint16 LE in logical units, tip pressure uint16 LE. Devices
// differ in report id and logical maxima; both come from the config (docs/input.md).
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

namespace mugen::runtime::input::pen {

constexpr uint16_t kUsagePageDigitizer = 0x0D;
constexpr uint16_t kUsagePen = 0x02;

constexpr size_t kReportSize = 8;
constexpr size_t kStatusOffset = 1;
constexpr size_t kXOffset = 2;
constexpr size_t kYOffset = 4;
constexpr size_t kPressureOffset = 6;
constexpr uint8_t kTipSwitch = 1 << 0;
constexpr uint8_t kBarrelSwitch = 1 << 1;
constexpr uint8_t kEraser = 1 << 2;
constexpr uint8_t kInvert = 1 << 3;
constexpr uint8_t kInRange = 1 << 4;

struct Layout {
  uint8_t report_id = 0x02;
  uint16_t max_x = 32767, max_y = 32767, max_pressure = 4095;
};

struct Report {
  bool tip = false, barrel = false, eraser = false, in_range = false;
  double x = 0, y = 0;   // [0, 1] across the active area
  double pressure = 0;   // [0, 1]
};

// nullopt for another report id, a wrong length, or values beyond the logical maxima.
std::optional<Report> parse(const uint8_t* data, size_t size, const Layout& layout = {});
std::vector<uint8_t> encode(const Report& r, const Layout& layout = {});

}  // namespace mugen::runtime::input::pen
