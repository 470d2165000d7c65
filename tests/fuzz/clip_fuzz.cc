// Clip files through ClipReader: header and index, then every frame (at most 64) and skeleton.
#include <algorithm>

#include "core/clip.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  MUGEN_FUZZ_BODY({
    const mugen::ClipReader r(mugen::fuzz::writeInput("x.clip", data, size));
    for (uint32_t i = 0; i < std::min<uint32_t>(r.frameCount(), 64); ++i) {
      try {
        (void)r.read(i, true);
        (void)r.readSkeleton(i);
      } catch (const mugen::Error& e) {
        mugen::fuzz::checkRefusal(e);  // one bad frame; the others must still read
      }
    }
  });
}
