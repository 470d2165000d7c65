// PLY meshes (ASCII and binary) through readPly.
#include "core/mesh.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  MUGEN_FUZZ_BODY(mugen::readPly(mugen::fuzz::writeInput("mesh.ply", data, size)));
}
