// Where an actor stands: the transform from the actor's own +Z-up frame to the studio's world,
// built from the actor's reference pose (its bounds) and the requested ActorPlacement.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>

#include "capture/studio/actor.h"

namespace mugen::studio {

// glTF is +Y up (and faces +Z); the studio is +Z up. A +90 degree turn about X maps +Y to +Z and
// the glTF front (+Z) to -Y.
Eigen::Matrix4d zupFromYup();

// world_from_actor: scales the reference pose's height (z extent) to placement.height_m (unless
// 0), puts its lowest point on the floor (z = 0), centres its floor-plane bounding box on
// (x, y), and turns it by yaw about +Z. Throws mugen::Error naming `actor` for a negative or
// non-finite placement, or a reference pose without height.
Eigen::Matrix4d worldFromActor(const ActorPlacement& placement,
                               const Eigen::AlignedBox3d& reference_bounds,
                               const std::string& actor);

// Maps mesh positions, normals and joint positions of `posed` by world_from_actor (a similarity).
void transformPosed(const Eigen::Matrix4d& world_from_actor, PosedActor* posed);

}  // namespace mugen::studio
