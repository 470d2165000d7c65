#include "runtime/input/spacemouse/spacemouse.h"

#include "core/bytes.h"

namespace mugen::runtime::input::spacemouse {

namespace {

Eigen::Vector3d axes(const uint8_t* d, size_t size, size_t off) {
  return Eigen::Vector3d(mugen::bytes::load<int16_t>(d, size, off), mugen::bytes::load<int16_t>(d, size, off + 2), mugen::bytes::load<int16_t>(d, size, off + 4)) /
         kAxisLimit;
}

}  // namespace

std::optional<Report> parse(const uint8_t* data, size_t size) {
  if (data == nullptr || size == 0) return std::nullopt;
  Report r;
  switch (data[0]) {
    case kReportTranslation:
      if (size == kAxisReportSize) {
        r.translation = axes(data, size, 1);
      } else if (size == kCombinedReportSize) {
        r.translation = axes(data, size, 1);
        r.rotation = axes(data, size, 7);
      } else {
        return std::nullopt;
      }
      return r;
    case kReportRotation:
      if (size != kAxisReportSize) return std::nullopt;
      r.rotation = axes(data, size, 1);
      return r;
    case kReportButtons: {
      if (size < 2 || size > 1 + kMaxButtonBytes) return std::nullopt;
      uint32_t b = 0;
      for (size_t i = 1; i < size; ++i) b |= static_cast<uint32_t>(data[i]) << (8 * (i - 1));
      r.buttons = b;
      return r;
    }
    default:
      return std::nullopt;
  }
}

std::vector<uint8_t> encodeAxes(uint8_t id, const std::array<int16_t, 3>& counts) {
  std::vector<uint8_t> b(kAxisReportSize, 0);
  b[0] = id;
  for (int i = 0; i < 3; ++i) mugen::bytes::store<int16_t>(b, 1 + 2 * i, counts[i]);
  return b;
}

}  // namespace mugen::runtime::input::spacemouse
