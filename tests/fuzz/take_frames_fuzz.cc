// A camera's frame records (frames/cam1.frames) as the input, in an otherwise valid take.
#include "tests/fuzz/take_fuzz_base.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  MUGEN_FUZZ_BODY(mugen::fuzz::readTake(mugen::fuzz::layTake("frames/cam1.frames", data, size)));
}
