#include "capture/studio/builtin_body.h"

#include <algorithm>
#include <cmath>

namespace mugen::studio::builtin {
namespace {

// Where the demo actor's measures go on a varied body: heights through the legs, the torso
// and the head (each rides on the part below it), every length scaled with the height. With
// every proportion 1 each measure comes out bit for bit as written.
struct Measure {
  const Proportions& p;
  double z(double z0) const {
    double v;
    if (z0 <= 0.92) v = z0 * p.legs;
    else if (z0 <= 1.47) v = z0 * p.torso + 0.92 * (p.legs - p.torso);
    else v = z0 + 1.47 * (p.torso - 1) + 0.92 * (p.legs - p.torso);
    return v * p.height;
  }
  double h(double length) const { return length * p.height; }
};

// How much a garment stands off the tight fit, metres: zero for the demo actor.
struct Fit {
  double trunk = 0;                 // chest, belly, pelvis, shoulders
  double upper_a = 0, upper_b = 0;  // upper arm at shoulder and elbow
  double fore_a = 0, fore_b = 0;    // forearm at elbow and wrist
  double thigh_a = 0, thigh_b = 0, shin_a = 0, shin_b = 0;
};

Fit fitOf(const Style& st) {
  Fit f;
  if (st.clothes == Clothes::kLoose) {
    f.upper_a = 0.016, f.upper_b = 0.019, f.fore_a = 0.018, f.fore_b = 0.02;
    f.thigh_a = 0.015, f.thigh_b = 0.02, f.shin_a = 0.02, f.shin_b = 0.025;
  } else if (st.clothes == Clothes::kCoat) {
    f.trunk = 0.015;
    f.upper_a = 0.01, f.upper_b = 0.012, f.fore_a = 0.012, f.fore_b = 0.014;
  }
  return f;
}

void addJoints(Body& b, const Style& st) {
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
  const Proportions& p = st.body;
  const Measure m{p};
  b.rest.resize(kJointCount);
  b.rest[kPelvis] = V(0, 0, m.z(0.98));
  b.rest[kSpine] = V(0, 0, m.z(1.10));
  b.rest[kChest] = V(0, 0, m.z(1.28));
  b.rest[kNeck] = V(0, 0, m.z(1.47));
  b.rest[kHead] = V(0, 0, m.z(1.57));
  b.rest[kHeadTop] = V(0, 0, m.z(1.75));
  // Arms hang 25 degrees out from the body: far enough from the torso that the distance-based
  // skin weights keep arm and torso apart.
  for (int side = 0; side < 2; ++side) {
    const double sx = side == 0 ? 1 : -1;  // left is +X
    const int sh = side == 0 ? kLShoulder : kRShoulder;
    const V down(sx * std::sin(25 * M_PI / 180), 0, -std::cos(25 * M_PI / 180));
    b.rest[sh] = V(sx * m.h(0.185 * p.shoulders), 0, m.z(1.43));
    b.rest[sh + 1] = b.rest[sh] + m.h(0.28 * p.arms) * down;
    b.rest[sh + 2] = b.rest[sh + 1] + m.h(0.25 * p.arms) * down;
    b.rest[sh + 3] = b.rest[sh + 2] + m.h(0.17 * p.arms) * down;
    const int hip = side == 0 ? kLHip : kRHip;
    const double x = sx * m.h(0.095 * p.hips);
    b.rest[hip] = V(x, 0, m.z(0.92));
    b.rest[hip + 1] = V(x, 0, m.z(0.50));  // straight legs: the squat solve is exact
    b.rest[hip + 2] = V(x, 0, m.z(0.085));
    b.rest[hip + 3] = V(x, m.h(-0.17), m.h(0.03));
  }
  b.thigh = 0.42 * p.legs * p.height;
  b.shin = 0.415 * p.legs * p.height;
  b.leg_scale = p.legs * p.height;
}

struct Shapes {
  Body& b;
  void capsule(Eigen::Vector3d a, Eigen::Vector3d c, double ra, double rc, int joint, Region region) {
    b.shapes.push_back(
        {.kind = Shape::Kind::kCapsule, .a = a, .b = c, .ra = ra, .rb = rc, .joint = joint, .region = region});
  }
  void ellipsoid(Eigen::Vector3d centre, Eigen::Vector3d radii, int joint, Region region) {
    b.shapes.push_back({.kind = Shape::Kind::kEllipsoid, .a = centre, .b = radii, .joint = joint, .region = region});
  }
  void cone(Eigen::Vector3d a, Eigen::Vector3d c, double ra, double rc, double squash, int joint,
            Region region) {
    capsule(a, c, ra, rc, joint, region);
    b.shapes.back().kind = Shape::Kind::kCone;
    b.shapes.back().squash = squash;
  }
};

// Hair beyond the short cap, a skirt's or a coat's cone, a hat or a backpack.
void addExtras(Body& b, const Style& st) {
  using V = Eigen::Vector3d;
  const Proportions& p = st.body;
  const Measure m{p};
  Shapes add{b};
  if (st.hair == Hair::kLong) {  // loose down the back to the shoulder blades
    add.ellipsoid(V(0, m.h(0.055), m.z(1.52)), V(0.095, 0.055, 0.17) * p.height, kHead, Region::kHair);
  } else if (st.hair == Hair::kPonytail) {
    add.capsule(V(0, m.h(0.085), m.z(1.66)), V(0, m.h(0.15), m.z(1.43)), m.h(0.034), m.h(0.022),
                kHead, Region::kHair);
  } else if (st.hair == Hair::kBuns && st.buns == 1) {
    add.ellipsoid(V(0, m.h(0.085), m.z(1.70)), V(0.05, 0.05, 0.05) * p.height, kHead, Region::kHair);
  } else if (st.hair == Hair::kBuns) {
    for (double sx : {1.0, -1.0})
      add.ellipsoid(V(sx * m.h(0.065), m.h(0.01), m.z(1.735)), V(0.048, 0.048, 0.045) * p.height,
                    kHead, Region::kHair);
  }
  // A skirt or a coat's tails: one cone around each leg, riding its hip so that the leg stays
  // inside when it swings; their union is one bell at rest, joined between the legs.
  if (st.clothes == Clothes::kSkirt || st.clothes == Clothes::kCoat) {
    const bool coat = st.clothes == Clothes::kCoat;
    const double hx = m.h(0.095 * p.hips), waist = m.h(0.165 * p.hips * p.girth);
    const double ra = waist - hx + m.h(coat ? 0.03 : 0.02), rb = ra + m.h(coat ? 0.08 : 0.09);
    for (int side = 0; side < 2; ++side) {
      const double sx = side == 0 ? 1 : -1;
      add.cone(V(sx * hx, 0, m.z(coat ? 1.02 : 1.0)), V(sx * (hx + m.h(0.02)), 0, m.z(st.hem)), ra, rb, 1.3,
               side == 0 ? kLHip : kRHip, coat ? Region::kCoat : Region::kTrousers);
    }
  }
  if (st.accessory == Accessory::kHat) {
    add.ellipsoid(V(0, m.h(-0.005), m.z(1.71)), V(0.088, 0.102, 0.075) * p.height, kHead,
                  Region::kAccessory);
    add.cone(V(0, m.h(-0.01), m.z(1.675)), V(0, m.h(-0.01), m.z(1.695)), m.h(0.15), m.h(0.15), 1.0,
             kHead, Region::kAccessory);
  } else if (st.accessory == Accessory::kBag) {  // a backpack
    add.ellipsoid(V(0, m.h(0.105 * p.girth + fitOf(st).trunk + 0.045), m.z(1.20)),
                  V(0.11, 0.055, 0.15) * p.height, kChest, Region::kAccessory);
  }
}

}  // namespace

Body makeBody(const Style& st) {
  Body b;
  addJoints(b, st);
  b.palette = st.colors;
  using V = Eigen::Vector3d;
  const Proportions& p = st.body;
  const Measure m{p};
  const Fit f = fitOf(st);
  const double g = p.girth, l = p.limbs;
  const bool coat = st.clothes == Clothes::kCoat;
  const Region top = coat ? Region::kCoat : Region::kShirt;
  const Region lower = coat ? Region::kCoat : Region::kTrousers;
  const bool sleeves = st.long_sleeves || coat || st.clothes == Clothes::kLoose;
  const Region legs = st.clothes == Clothes::kSkirt && st.bare_legs ? Region::kSkin : Region::kTrousers;
  Shapes add{b};
  add.ellipsoid(V(0, m.h(-0.01), m.z(1.655)), V(0.078, 0.095, 0.10) * p.height, kHead, Region::kSkin);
  add.capsule(V(0, 0, m.z(1.44)), V(0, 0, m.z(1.58)), m.h(0.052 * l), m.h(0.050 * l), kNeck, Region::kSkin);
  add.ellipsoid(V(0, 0, m.z(1.32)), V(0.17 * p.shoulders * g + f.trunk, 0.105 * g + f.trunk, 0.16) * p.height,
                kChest, top);
  add.capsule(V(-m.h(0.17 * p.shoulders), 0, m.z(1.415)), V(m.h(0.17 * p.shoulders), 0, m.z(1.415)),
              m.h(0.06 * l), m.h(0.06 * l), kChest, top);
  add.ellipsoid(V(0, 0, m.z(1.13)), V(0.145 * g + f.trunk, 0.095 * g + f.trunk, 0.14) * p.height, kSpine, top);
  add.ellipsoid(V(0, 0, m.z(0.95)), V(0.165 * p.hips * g + f.trunk, 0.105 * g + f.trunk, 0.11) * p.height,
                kPelvis, lower);
  for (int side = 0; side < 2; ++side) {
    const int sh = side == 0 ? kLShoulder : kRShoulder;
    const V down = (b.rest[sh + 3] - b.rest[sh]).normalized();
    add.capsule(b.rest[sh], b.rest[sh + 1], m.h(0.052 * l + f.upper_a), m.h(0.043 * l + f.upper_b), sh, top);
    add.capsule(b.rest[sh + 1], b.rest[sh + 2], m.h(0.042 * l + f.fore_a), m.h(0.032 * l + f.fore_b), sh + 1,
                sleeves ? top : Region::kSkin);
    add.capsule(b.rest[sh + 2] + m.h(0.03) * down, b.rest[sh + 3] - m.h(0.03) * down, m.h(0.038 * l),
                m.h(0.034 * l), sh + 2, Region::kSkin);
    const int hip = side == 0 ? kLHip : kRHip;
    const double x = b.rest[hip].x();
    add.capsule(b.rest[hip], b.rest[hip + 1], m.h(0.08 * l + f.thigh_a), m.h(0.055 * l + f.thigh_b), hip, legs);
    add.capsule(b.rest[hip + 1], b.rest[hip + 2], m.h(0.055 * l + f.shin_a), m.h(0.04 * l + f.shin_b), hip + 1,
                legs);
    add.capsule(V(x, m.h(0.035), m.h(0.05)), V(x, m.h(-0.15), m.h(0.042)), m.h(0.05), m.h(0.045), hip + 2,
                Region::kShoes);
  }
  addExtras(b, st);
  b.hair_low = m.z(1.585);
  b.hair_high = m.z(1.685);
  b.hair_back = m.h(0.02);
  return b;
}

namespace {

double smoothMin(double a, double b, double k) {
  const double h = std::clamp(0.5 + 0.5 * (b - a) / k, 0.0, 1.0);
  return b + (a - b) * h - k * h * (1 - h);
}

// Distance in the cone's half-plane (r across, y along the axis) to its trapezoid outline,
// negative inside; the Y squash stretches the cross-section, so off the X axis it is a bound.
double coneDistance(const Shape& s, const Eigen::Vector3d& p) {
  const Eigen::Vector3d axis = s.b - s.a;
  const double h = axis.norm();
  const Eigen::Vector3d u = axis / h;
  const Eigen::Vector3d d = p - s.a;
  const double y = d.dot(u);
  Eigen::Vector3d radial = d - y * u;
  radial.y() /= s.squash;
  const double r = radial.norm();
  auto segment = [&](double r0, double y0, double r1, double y1) {
    const Eigen::Vector2d a(r0, y0), ab(r1 - r0, y1 - y0), q(r, y);
    const double t = std::clamp((q - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
    return (q - (a + t * ab)).norm();
  };
  const double dist = std::min({segment(0, 0, s.ra, 0), segment(s.ra, 0, s.rb, h), segment(0, h, s.rb, h)});
  const bool inside = y >= 0 && y <= h && r <= s.ra + (s.rb - s.ra) * y / h;
  return inside ? -dist : dist;
}

}  // namespace

const Body& body() {
  static const Body b = makeBody(Style{});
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
  if (s.kind == Shape::Kind::kCone) return coneDistance(s, p);
  const Eigen::Vector3d ab = s.b - s.a;
  const double t = std::clamp((p - s.a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (p - (s.a + t * ab)).norm() - (s.ra + t * (s.rb - s.ra));
}

double bodyDistance(const Body& b, const Eigen::Vector3d& p) {
  double d = 1e9;
  for (const Shape& s : b.shapes) d = smoothMin(d, shapeDistance(s, p), b.blend_radius);
  return d;
}

Rgb regionColor(Region r) { return Style{}.color(r); }

}  // namespace mugen::studio::builtin
