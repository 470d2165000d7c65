// Middlebury multi-view *_par.txt through importMiddleburyPar.
#include "core/rig.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  MUGEN_FUZZ_BODY(mugen::importMiddleburyPar(mugen::fuzz::writeInput("x_par.txt", data, size), 640, 480));
}
