#include <memory>
#include <string>

#include "capture/studio/actor.h"
#include "capture/studio/builtin_actor.h"
#include "capture/studio/gltf_actor.h"

namespace mugen::studio {

std::unique_ptr<Actor> loadActor(const std::string& spec, const ActorPlacement& placement) {
  if (spec == "builtin") return makeBuiltinActor(placement);
  if (spec.rfind("builtin:", 0) == 0) return makeBuiltinActor(placement, builtin::parseStyle(spec));
  return loadGltfActor(spec, placement);
}

}  // namespace mugen::studio
