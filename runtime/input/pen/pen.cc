#include "runtime/input/pen/pen.h"

#include <algorithm>
#include <cmath>

#include "core/bytes.h"

namespace mugen::runtime::input::pen {

std::optional<Report> parse(const uint8_t* data, size_t size, const Layout& layout) {
  if (data == nullptr || size != kReportSize || data[0] != layout.report_id) return std::nullopt;
  const uint8_t s = data[kStatusOffset];
  if (s & ~(kTipSwitch | kBarrelSwitch | kEraser | kInvert | kInRange)) return std::nullopt;
  const uint16_t x = mugen::bytes::load<uint16_t>(data, size, kXOffset), y = mugen::bytes::load<uint16_t>(data, size, kYOffset);
  const uint16_t p = mugen::bytes::load<uint16_t>(data, size, kPressureOffset);
  if (x > layout.max_x || y > layout.max_y || p > layout.max_pressure) return std::nullopt;
  Report r;
  r.tip = s & kTipSwitch;
  r.barrel = s & kBarrelSwitch;
  r.eraser = s & kEraser;
  r.in_range = s & kInRange;
  r.x = static_cast<double>(x) / layout.max_x;
  r.y = static_cast<double>(y) / layout.max_y;
  r.pressure = static_cast<double>(p) / layout.max_pressure;
  return r;
}

std::vector<uint8_t> encode(const Report& r, const Layout& layout) {
  std::vector<uint8_t> b(kReportSize, 0);
  b[0] = layout.report_id;
  b[kStatusOffset] = static_cast<uint8_t>((r.tip ? kTipSwitch : 0) | (r.barrel ? kBarrelSwitch : 0) |
                                          (r.eraser ? kEraser : 0) | (r.in_range ? kInRange : 0));
  auto q = [](double v, uint16_t max) {
    return static_cast<uint16_t>(std::lround(std::clamp(v, 0.0, 1.0) * max));
  };
  mugen::bytes::store<uint16_t>(b, kXOffset, q(r.x, layout.max_x));
  mugen::bytes::store<uint16_t>(b, kYOffset, q(r.y, layout.max_y));
  mugen::bytes::store<uint16_t>(b, kPressureOffset, q(r.pressure, layout.max_pressure));
  return b;
}

}  // namespace mugen::runtime::input::pen
