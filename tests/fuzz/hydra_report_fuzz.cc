// The hydra profile's HID report parser on raw report bytes as hidraw delivers them.
#include "runtime/input/hydra/hydra.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  MUGEN_FUZZ_BODY((void)mugen::runtime::input::hydra::parse(data, size));
}
