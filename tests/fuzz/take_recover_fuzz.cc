// Recovery after a crash: take.json is gone and a camera's frame records (frames/cam1.frames)
// are the input; recoverTake rebuilds the index, and what it made is opened and read.
#include "tests/fuzz/take_fuzz_base.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  MUGEN_FUZZ_BODY({
    const std::string dir = mugen::fuzz::layTake("frames/cam1.frames", data, size, "take.json");
    mugen::recoverTake(dir);
    mugen::fuzz::readTake(dir);
  });
}
