// The write-ahead index (frames/index.wal) as the input, in an otherwise valid take.
#include "tests/fuzz/take_fuzz_base.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  MUGEN_FUZZ_BODY(mugen::fuzz::readTake(mugen::fuzz::layTake("frames/index.wal", data, size)));
}
