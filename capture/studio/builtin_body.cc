#include "capture/studio/builtin_body.h"

#include <algorithm>
#include <cmath>

namespace mugen::studio::builtin {
namespace {

Body makeBody() {
  Body b;
  const char* names[kJointCount] = {
      "pelvis",     "spine",   "chest",   "neck",     "head",       "head_top",
      "l_shoulder", "l_elbow", "l_wrist", "l_hand_end", "r_shoulder", "r_elbow",
      "r_wrist",    "r_hand_end", "l_hip", "l_knee",  "l_ankle",    "l_toe",
      "r_hip",      "r_knee",  "r_ankle", "r_toe"};
  const int parents[kJointCount] = {-1,        kPelvis,  kSpine,   kChest,     kNeck,   kHead,
                                    kChest,    kLShoulder, kLElbow,  kLWrist,    kChest,  kRShoulder,
                                    kRElbow,   kRWrist,  kPelvis,   kLHip,      kLKnee,  kLAnkle,
                                    kPelvis,   kRHip,    kRKnee,    kRAnkle};
  for (int j = 0; j < kJointCount; ++j) b.joints.push_back({names[j], parents[j]});

  using V = Eigen::Vector3d;
  b.rest.resize(kJointCount);
  b.rest[kPelvis] = V(0, 0, 0.98);
  b.rest[kSpine] = V(0, 0, 1.10);
  b.rest[kChest] = V(0, 0, 1.28);
  b.rest[kNeck] = V(0, 0, 1.47);
  b.rest[kHead] = V(0, 0, 1.57);
  b.rest[kHeadTop] = V(0, 0, 1.75);
  // Arms hang 25 degrees out from the body: far enough from the torso that the distance-based
  // skin weights keep arm and torso apart.
  for (int side = 0; side < 2; ++side) {
    const double sx = side == 0 ? 1 : -1;  // left is +X
    const int sh = side == 0 ? kLShoulder : kRShoulder;
    const V down(sx * std::sin(25 * M_PI / 180), 0, -std::cos(25 * M_PI / 180));
    b.rest[sh] = V(sx * 0.185, 0, 1.43);
    b.rest[sh + 1] = b.rest[sh] + 0.28 * down;
    b.rest[sh + 2] = b.rest[sh + 1] + 0.25 * down;
    b.rest[sh + 3] = b.rest[sh + 2] + 0.17 * down;
    const int hip = side == 0 ? kLHip : kRHip;
    b.rest[hip] = V(sx * 0.095, 0, 0.92);
    b.rest[hip + 1] = V(sx * 0.095, 0, 0.50);  // straight legs: the squat solve is exact
    b.rest[hip + 2] = V(sx * 0.095, 0, 0.085);
    b.rest[hip + 3] = V(sx * 0.095, -0.17, 0.03);
  }

  auto capsule = [&](V a, V c, double ra, double rc, int joint, Region region) {
    Shape s;
    s.kind = Shape::Kind::kCapsule;
    s.a = a;
    s.b = c;
    s.ra = ra;
    s.rb = rc;
    s.joint = joint;
    s.region = region;
    b.shapes.push_back(s);
  };
  auto ellipsoid = [&](V centre, V radii, int joint, Region region) {
    Shape s;
    s.kind = Shape::Kind::kEllipsoid;
    s.a = centre;
    s.b = radii;
    s.joint = joint;
    s.region = region;
    b.shapes.push_back(s);
  };
  ellipsoid(V(0, -0.01, 1.655), V(0.078, 0.095, 0.10), kHead, Region::kSkin);
  capsule(V(0, 0, 1.44), V(0, 0, 1.58), 0.052, 0.050, kNeck, Region::kSkin);
  ellipsoid(V(0, 0, 1.32), V(0.17, 0.105, 0.16), kChest, Region::kShirt);
  capsule(V(-0.17, 0, 1.415), V(0.17, 0, 1.415), 0.06, 0.06, kChest, Region::kShirt);
  ellipsoid(V(0, 0, 1.13), V(0.145, 0.095, 0.14), kSpine, Region::kShirt);
  ellipsoid(V(0, 0, 0.95), V(0.165, 0.105, 0.11), kPelvis, Region::kTrousers);
  for (int side = 0; side < 2; ++side) {
    const int sh = side == 0 ? kLShoulder : kRShoulder;
    const V down = (b.rest[sh + 3] - b.rest[sh]).normalized();
    capsule(b.rest[sh], b.rest[sh + 1], 0.052, 0.043, sh, Region::kShirt);
    capsule(b.rest[sh + 1], b.rest[sh + 2], 0.042, 0.032, sh + 1, Region::kSkin);
    capsule(b.rest[sh + 2] + 0.03 * down, b.rest[sh + 3] - 0.03 * down, 0.038, 0.034, sh + 2,
            Region::kSkin);
    const int hip = side == 0 ? kLHip : kRHip;
    const double x = b.rest[hip].x();
    capsule(b.rest[hip], b.rest[hip + 1], 0.08, 0.055, hip, Region::kTrousers);
    capsule(b.rest[hip + 1], b.rest[hip + 2], 0.055, 0.04, hip + 1, Region::kTrousers);
    capsule(V(x, 0.035, 0.05), V(x, -0.15, 0.042), 0.05, 0.045, hip + 2, Region::kShoes);
  }
  return b;
}

double smoothMin(double a, double b, double k) {
  const double h = std::clamp(0.5 + 0.5 * (b - a) / k, 0.0, 1.0);
  return b + (a - b) * h - k * h * (1 - h);
}

}  // namespace

const Body& body() {
  static const Body b = makeBody();
  return b;
}

double shapeDistance(const Shape& s, const Eigen::Vector3d& p) {
  if (s.kind == Shape::Kind::kEllipsoid) {
    // The usual first-order ellipsoid distance: exact on the surface, a bound elsewhere.
    const Eigen::Vector3d q = (p - s.a).cwiseQuotient(s.b);
    const double k0 = q.norm();
    const double k1 = (p - s.a).cwiseQuotient(s.b.cwiseProduct(s.b)).norm();
    return k1 > 0 ? k0 * (k0 - 1) / k1 : -s.b.minCoeff();
  }
  const Eigen::Vector3d ab = s.b - s.a;
  const double t = std::clamp((p - s.a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (p - (s.a + t * ab)).norm() - (s.ra + t * (s.rb - s.ra));
}

double bodyDistance(const Body& b, const Eigen::Vector3d& p) {
  double d = 1e9;
  for (const Shape& s : b.shapes) d = smoothMin(d, shapeDistance(s, p), b.blend_radius);
  return d;
}

Rgb regionColor(Region r) {
  switch (r) {
    case Region::kSkin: return {224, 176, 146};
    case Region::kHair: return {110, 46, 28};
    case Region::kShirt: return {38, 92, 168};
    case Region::kTrousers: return {46, 56, 92};
    case Region::kShoes: return {122, 46, 30};
  }
  return {200, 200, 200};
}

}  // namespace mugen::studio::builtin
