#include <memory>
#include <string>

#include "capture/studio/actor.h"
#include "capture/studio/builtin_actor.h"
#include "capture/studio/gltf_actor.h"

namespace mugen::studio {

std::unique_ptr<Actor> loadActor(const std::string& spec, const ActorPlacement& placement) {
  if (spec == "builtin") return makeBuiltinActor(placement);
  return loadGltfActor(spec, placement);
}

}  // namespace mugen::studio
