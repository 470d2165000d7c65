// The built-in actor: a procedural humanoid (builtin_body.h) that needs no file, with five
// procedural motions (builtin_motions.h).
#pragma once

#include <memory>

#include "capture/studio/actor.h"

namespace mugen::studio {

// The reference pose for placement is the rest A-pose (1.75 m tall, feet on the floor).
std::unique_ptr<Actor> makeBuiltinActor(const ActorPlacement& placement);

}  // namespace mugen::studio
