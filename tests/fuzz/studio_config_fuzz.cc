// The studio config (the capture daemon's) through StudioConfig::parse.
#include "capture/config/studio_config.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  MUGEN_FUZZ_BODY(mugen::capture::StudioConfig::parse(std::string(reinterpret_cast<const char*>(data), size),
                                                      mugen::fuzz::path("studio.json")));
}
