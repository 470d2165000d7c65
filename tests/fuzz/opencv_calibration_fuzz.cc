// OpenCV FileStorage calibrations (YAML or XML, by the first bytes) through importOpenCvCamera.
#include <cstring>

#include "core/rig.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const bool xml = size >= 5 && std::memcmp(data, "<?xml", 5) == 0;
  MUGEN_FUZZ_BODY(mugen::importOpenCvCamera(mugen::fuzz::writeInput(xml ? "cam.xml" : "cam.yml", data, size),
                                            "cam", 0.001, {}, 640, 480));
}
