// rig.json through Rig::load.
#include "core/rig.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  MUGEN_FUZZ_BODY(mugen::Rig::load(mugen::fuzz::writeInput("rig.json", data, size)).validate("rig"));
}
