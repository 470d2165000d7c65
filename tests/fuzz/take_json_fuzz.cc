// take.json: a take whose metadata is the input, opened and read.
#include "tests/fuzz/take_fuzz_base.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  MUGEN_FUZZ_BODY(mugen::fuzz::readTake(mugen::fuzz::layTake("take.json", data, size)));
}
