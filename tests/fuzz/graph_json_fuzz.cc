// graph.json through MotionGraph::load.
#include "core/graph.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  MUGEN_FUZZ_BODY(mugen::MotionGraph::load(mugen::fuzz::writeInput("graph.json", data, size)));
}
