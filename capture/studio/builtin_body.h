// The built-in humanoid's body plan: a skeleton of named joints in a relaxed A-pose (1.75 m,
// facing -Y, its left towards +X, feet on z = 0) and the limb shapes whose smooth union is its
// skin. Every shape rides one joint (the bone it belongs to) and is dressed in one region's colour.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "capture/studio/actor.h"
#include "capture/studio/skinning.h"
#include "core/mesh.h"

namespace mugen::studio::builtin {

enum Joint : int {
  kPelvis, kSpine, kChest, kNeck, kHead, kHeadTop,
  kLShoulder, kLElbow, kLWrist, kLHandEnd,
  kRShoulder, kRElbow, kRWrist, kRHandEnd,
  kLHip, kLKnee, kLAnkle, kLToe,
  kRHip, kRKnee, kRAnkle, kRToe,
  kJointCount
};

enum class Region { kSkin, kHair, kShirt, kTrousers, kShoes };

struct Shape {
  enum class Kind { kCapsule, kEllipsoid } kind = Kind::kCapsule;
  Eigen::Vector3d a, b;         // capsule axis ends; ellipsoid: a = centre, b = radii
  double ra = 0, rb = 0;        // capsule radius at a and at b (tapered)
  int joint = 0;                // the bone the shape's skin follows
  Region region = Region::kSkin;
};

struct Body {
  std::vector<JointInfo> joints;             // names and parents
  std::vector<Eigen::Vector3d> rest;         // rest positions, world (actor) frame
  std::vector<Shape> shapes;
  double blend_radius = 0.025;               // smooth-union width, metres
};

const Body& body();

double shapeDistance(const Shape& s, const Eigen::Vector3d& p);  // signed, about metres
double bodyDistance(const Body& b, const Eigen::Vector3d& p);    // smooth union of all shapes
Rgb regionColor(Region r);

// The rest-pose skin: a closed outward-wound mesh with colours, and its skin binding (weights
// from the distance to each bone's shapes). Meshed once per process and cached.
struct RestSkin {
  Mesh mesh;
  SkinBinding binding;  // joint indices into body().joints
};
const RestSkin& restSkin();

}  // namespace mugen::studio::builtin
