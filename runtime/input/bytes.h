// Little-endian field access for HID reports. Callers check the report length first; these
// never read past `size` (they return 0 there) so a wrong offset cannot read out of bounds.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace mugen::runtime::input {

inline int16_t readI16(const uint8_t* p, size_t size, size_t off) {
  if (off + 2 > size) return 0;
  return static_cast<int16_t>(static_cast<uint16_t>(p[off] | (p[off + 1] << 8)));
}
inline uint16_t readU16(const uint8_t* p, size_t size, size_t off) {
  if (off + 2 > size) return 0;
  return static_cast<uint16_t>(p[off] | (p[off + 1] << 8));
}
inline void writeI16(std::vector<uint8_t>& b, size_t off, int16_t v) {
  const auto u = static_cast<uint16_t>(v);
  b[off] = static_cast<uint8_t>(u & 0xff);
  b[off + 1] = static_cast<uint8_t>(u >> 8);
}
inline void writeU16(std::vector<uint8_t>& b, size_t off, uint16_t v) {
  b[off] = static_cast<uint8_t>(v & 0xff);
  b[off + 1] = static_cast<uint8_t>(v >> 8);
}

}  // namespace mugen::runtime::input
