#include "runtime/input/hydra/hydra.h"

#include <algorithm>
#include <cmath>

#include "core/bytes.h"

namespace mugen::runtime::input::hydra {

namespace {

std::vector<uint8_t> featureReport(uint8_t mode, uint8_t tail) {
  std::vector<uint8_t> b(kFeatureReportSize, 0);
  b[6] = 0x01;
  b[8] = 0x04;
  b[9] = mode;
  b[89] = tail;
  return b;
}

int16_t clampI16(double v) {
  return static_cast<int16_t>(std::lround(std::clamp(v, -32768.0, 32767.0)));
}

}  // namespace

std::vector<uint8_t> motionModeFeatureReport() { return featureReport(0x03, 0x06); }
std::vector<uint8_t> gamepadModeFeatureReport() { return featureReport(0x00, 0x05); }

std::optional<Report> parse(const uint8_t* data, size_t size) {
  if (data == nullptr || size != kReportSize) return std::nullopt;
  Report r;
  r.sequence = data[kSequenceOffset];
  for (size_t c = 0; c < 2; ++c) {
    const size_t o = kControllerOffset[c];
    Controller& k = r.controllers[c];
    for (int i = 0; i < 3; ++i) k.position_mm[i] = mugen::bytes::load<int16_t>(data, size, o + kPositionOffset + 2 * i);
    const double w = mugen::bytes::load<int16_t>(data, size, o + kQuaternionOffset) * kQuaternionScale;
    const double x = mugen::bytes::load<int16_t>(data, size, o + kQuaternionOffset + 2) * kQuaternionScale;
    const double y = mugen::bytes::load<int16_t>(data, size, o + kQuaternionOffset + 4) * kQuaternionScale;
    const double z = mugen::bytes::load<int16_t>(data, size, o + kQuaternionOffset + 6) * kQuaternionScale;
    const double n = std::sqrt(w * w + x * x + y * y + z * z);
    // Motion reports carry unit quaternions (to int16 rounding); anything far off is not one.
    if (!(n > 0.9 && n < 1.1)) return std::nullopt;
    k.orientation = Eigen::Quaterniond(w / n, x / n, y / n, z / n);
    k.buttons = data[o + kButtonsOffset];
    k.joystick = {mugen::bytes::load<int16_t>(data, size, o + kJoystickOffset) * kQuaternionScale,
                  mugen::bytes::load<int16_t>(data, size, o + kJoystickOffset + 2) * kQuaternionScale};
    k.trigger = data[o + kTriggerOffset] / 255.0;
  }
  return r;
}

std::vector<uint8_t> encode(const Report& r) {
  std::vector<uint8_t> b(kReportSize, 0);
  b[kSequenceOffset] = r.sequence;
  for (size_t c = 0; c < 2; ++c) {
    const size_t o = kControllerOffset[c];
    const Controller& k = r.controllers[c];
    for (int i = 0; i < 3; ++i) mugen::bytes::store<int16_t>(b, o + kPositionOffset + 2 * i, clampI16(k.position_mm[i]));
    const Eigen::Quaterniond q = k.orientation.normalized();
    const double s = 32767.0;  // 1.0 itself does not fit an int16
    mugen::bytes::store<int16_t>(b, o + kQuaternionOffset, clampI16(q.w() * s));
    mugen::bytes::store<int16_t>(b, o + kQuaternionOffset + 2, clampI16(q.x() * s));
    mugen::bytes::store<int16_t>(b, o + kQuaternionOffset + 4, clampI16(q.y() * s));
    mugen::bytes::store<int16_t>(b, o + kQuaternionOffset + 6, clampI16(q.z() * s));
    b[o + kButtonsOffset] = k.buttons;
    mugen::bytes::store<int16_t>(b, o + kJoystickOffset, clampI16(k.joystick.x() * 32768.0));
    mugen::bytes::store<int16_t>(b, o + kJoystickOffset + 2, clampI16(k.joystick.y() * 32768.0));
    b[o + kTriggerOffset] = static_cast<uint8_t>(std::lround(std::clamp(k.trigger, 0.0, 1.0) * 255));
  }
  return b;
}

}  // namespace mugen::runtime::input::hydra
