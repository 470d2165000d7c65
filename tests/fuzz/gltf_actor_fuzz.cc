// glTF 2.0 assets (.glb, or .gltf JSON with embedded buffers, by the first bytes) through the
// actor loader, then posed at the start of each motion (at most 4).
#include <cstring>

#include "capture/studio/gltf_actor.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const bool glb = size >= 4 && std::memcmp(data, "glTF", 4) == 0;
  MUGEN_FUZZ_BODY({
    const auto actor = mugen::studio::loadGltfActor(
        mugen::fuzz::writeInput(glb ? "actor.glb" : "actor.gltf", data, size), {});
    const auto motions = actor->motions();
    for (size_t i = 0; i < motions.size() && i < 4; ++i) (void)actor->pose(motions[i].name, 0.5);
  });
}
