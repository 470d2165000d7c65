// The built-in humanoid's body plan: a skeleton of named joints in a relaxed A-pose (the demo
// actor: 1.75 m, facing -Y, its left towards +X, feet on z = 0) and the limb shapes whose smooth
// union is its skin. Every shape rides one joint (the bone it belongs to) and is dressed in one
// region's colour. A style (builtin_style.h) varies proportions, hair, clothes and colours.
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "capture/studio/actor.h"
#include "capture/studio/builtin_style.h"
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

struct Shape {
  // A cone is a capped, tapered cone from a (radius ra) to b (radius rb) with flat ends, its
  // cross-section squashed along Y by `squash` (a skirt, a coat's tails).
  enum class Kind { kCapsule, kEllipsoid, kCone } kind = Kind::kCapsule;
  Eigen::Vector3d a, b;         // capsule, cone: axis ends; ellipsoid: a = centre, b = radii
  double ra = 0, rb = 0;        // capsule, cone: radius at a and at b (tapered)
  double squash = 1;            // cone: depth (Y) over width
  int joint = 0;                // the bone the shape's skin follows
  Region region = Region::kSkin;
};

struct Body {
  std::vector<JointInfo> joints;             // names and parents
  std::vector<Eigen::Vector3d> rest;         // rest positions, world (actor) frame
  std::vector<Shape> shapes;
  double blend_radius = 0.025;               // smooth-union width, metres
  std::array<Rgb, kRegionCount> palette;     // colour per region
  // Short hair: a skin vertex of the head above hair_low that is above hair_high or behind
  // hair_back (Y; the face looks along -Y) is hair.
  double hair_low = 1.585, hair_high = 1.685, hair_back = 0.02;
  double thigh = 0.42, shin = 0.415;         // hip to knee, knee to ankle (straight legs)
  double leg_scale = 1;                      // squat depths scale with the legs
};

const Body& body();                // the demo actor
Body makeBody(const Style& style);  // makeBody(Style{}) is body()

double shapeDistance(const Shape& s, const Eigen::Vector3d& p);  // signed, about metres
double bodyDistance(const Body& b, const Eigen::Vector3d& p);    // smooth union of all shapes
Rgb regionColor(Region r);  // the demo actor's

// The rest-pose skin: a closed outward-wound mesh with colours, and its skin binding (weights
// from the distance to each bone's shapes). Meshed once per process and cached.
struct RestSkin {
  Mesh mesh;
  SkinBinding binding;  // joint indices into body().joints
};
const RestSkin& restSkin();  // the demo actor's
RestSkin buildRestSkin(const Body& b);

}  // namespace mugen::studio::builtin
