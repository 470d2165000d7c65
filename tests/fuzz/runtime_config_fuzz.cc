// The runtime config and its interaction section through their loaders.
#include "runtime/input/input_config.h"
#include "runtime/runtime_config.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string p = mugen::fuzz::writeInput("runtime.json", data, size);
  try {
    (void)mugen::runtime::RuntimeConfig::load(p);
  } catch (const mugen::Error& e) {
    mugen::fuzz::checkRefusal(e);
  }
  MUGEN_FUZZ_BODY(mugen::runtime::input::loadInteractionConfig(p));
}
