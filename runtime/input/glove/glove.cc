#include "runtime/input/glove/glove.h"

#include <algorithm>

#include "core/bytes.h"

namespace mugen::runtime::input::glove {

std::optional<Report> parse(const uint8_t* data, size_t size, const Calibration& cal) {
  if (data == nullptr || size != kReportSize || data[0] != kReportId) return std::nullopt;
  Report r;
  for (size_t i = 0; i < kFingers; ++i) {
    r.raw[i] = mugen::bytes::load<uint16_t>(data, size, kFlexOffset + 2 * i);
    const double span = static_cast<double>(cal.bent[i]) - cal.open[i];
    r.flexion[i] = span == 0 ? 0 : std::clamp((r.raw[i] - static_cast<double>(cal.open[i])) / span, 0.0, 1.0);
  }
  return r;
}

std::vector<uint8_t> encode(const std::array<uint16_t, kFingers>& raw) {
  std::vector<uint8_t> b(kReportSize, 0);
  b[0] = kReportId;
  for (size_t i = 0; i < kFingers; ++i) mugen::bytes::store<uint16_t>(b, kFlexOffset + 2 * i, raw[i]);
  return b;
}

}  // namespace mugen::runtime::input::glove
