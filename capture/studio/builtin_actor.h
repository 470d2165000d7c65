// The built-in actor: a procedural humanoid (builtin_body.h) that needs no file, with five
// procedural motions (builtin_motions.h).
#pragma once

#include <memory>

#include "capture/studio/actor.h"
#include "capture/studio/builtin_style.h"

namespace mugen::studio {

// The reference pose for placement is the rest A-pose (the demo actor: 1.75 m tall, feet on
// the floor). A style other than the default is meshed once per process and style.
std::unique_ptr<Actor> makeBuiltinActor(const ActorPlacement& placement,
                                        const builtin::Style& style = {});

}  // namespace mugen::studio
