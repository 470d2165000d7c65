// libFuzzer harness for one stored frame record (core/take.h decodeFrameRecord): the record
// as given, then with its payload size and both CRCs made consistent so that mutations reach
// the codecs themselves.
// Seeds (corpus/take_record/) are records the take writer made: raw, zstd and LZ4 with filters.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#include "core/error.h"
#include "core/fileio.h"
#include "core/take.h"

namespace {
void tryDecode(const uint8_t* data, size_t n) {
  try {
    const mugen::Image img = mugen::decodeFrameRecord(data, n, "fuzz");
    if (img.data.size() != img.expectedSize()) __builtin_trap();  // a decoded image is whole
  } catch (const mugen::Error&) {
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  tryDecode(data, size);
  if (size < 48) return 0;
  std::vector<uint8_t> b(data, data + size);
  const uint64_t payload = size - 48;
  std::memcpy(b.data() + 32, &payload, 8);
  const uint32_t payload_crc = mugen::crc32(b.data() + 48, b.size() - 48);
  std::memcpy(b.data() + 40, &payload_crc, 4);
  const uint32_t header_crc = mugen::crc32(b.data(), 44);
  std::memcpy(b.data() + 44, &header_crc, 4);
  tryDecode(b.data(), b.size());
  return 0;
}
