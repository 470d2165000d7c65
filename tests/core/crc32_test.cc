// core/fileio.h's crc32 guards every record of takes and clips: it must stay the standard
// CRC-32 (IEEE 802.3, reflected, as zlib) however it is computed.
#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "core/fileio.h"

namespace {
// The definition, one bit at a time.
uint32_t crcBitwise(const uint8_t* p, size_t n, uint32_t crc = 0) {
  crc = ~crc;
  for (size_t i = 0; i < n; ++i) {
    crc ^= p[i];
    for (int k = 0; k < 8; ++k) crc = (crc & 1) ? 0xEDB88320u ^ (crc >> 1) : crc >> 1;
  }
  return ~crc;
}
}  // namespace

TEST(Crc32, CheckValueOfTheStandard) {
  const std::string s = "123456789";
  EXPECT_EQ(mugen::crc32(s.data(), s.size()), 0xCBF43926u);
  EXPECT_EQ(mugen::crc32(s.data(), 0), 0u);
}

TEST(Crc32, EveryLengthAndAlignmentMatchesTheBitwiseDefinition) {
  std::mt19937 rng(7);
  std::vector<uint8_t> buf(300);
  for (auto& b : buf) b = static_cast<uint8_t>(rng());
  for (size_t off = 0; off < 8; ++off)
    for (size_t n = 0; off + n <= 200; ++n)
      ASSERT_EQ(mugen::crc32(buf.data() + off, n), crcBitwise(buf.data() + off, n)) << off << " " << n;
  // Chaining: crc of a whole equals the crc continued over its parts.
  const uint32_t whole = mugen::crc32(buf.data(), buf.size());
  const uint32_t first = mugen::crc32(buf.data(), 123);
  EXPECT_EQ(mugen::crc32(buf.data() + 123, buf.size() - 123, first), whole);
}
