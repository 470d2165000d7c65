// The reconstruction config through ReconstructConfig::load.
#include "preprocess/reconstruct/config.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  MUGEN_FUZZ_BODY(mugen::reconstruct::ReconstructConfig::load(mugen::fuzz::writeInput("reconstruct.json", data, size)));
}
