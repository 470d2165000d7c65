#include "capture/studio/builtin_motions.h"

#include <algorithm>
#include <cmath>

namespace mugen::studio::builtin {
namespace {

using Eigen::AngleAxisd;
using Eigen::Quaterniond;
using Eigen::Vector3d;

constexpr double kDeg = M_PI / 180;

// Limbs hang along -Z: a rotation about -X... written out so each call reads as anatomy.
Quaterniond rotX(double deg) { return Quaterniond(AngleAxisd(deg * kDeg, Vector3d::UnitX())); }
Quaterniond rotY(double deg) { return Quaterniond(AngleAxisd(deg * kDeg, Vector3d::UnitY())); }
Quaterniond rotZ(double deg) { return Quaterniond(AngleAxisd(deg * kDeg, Vector3d::UnitZ())); }
// A hanging limb swung forward (towards -Y) by deg.
Quaterniond flex(double deg) { return rotX(-deg); }
// An upright part (spine, head) tipped forward by deg.
Quaterniond lean(double deg) { return rotX(deg); }
// Arm out sideways by deg (side 0 left, +X; side 1 right, -X); negative brings it in.
Quaterniond abduct(int side, double deg) { return rotY(side == 0 ? -deg : deg); }

double smooth(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3 - 2 * x);
}
// 0 -> 1 over [a, b], smoothly.
double ramp(double t, double a, double b) { return smooth((t - a) / (b - a)); }

// Legs folded so the pelvis drops by `depth` (for the demo actor's legs; scaled with the body's)
// with the feet flat where they were (a two-bone solve in the sagittal plane), and the trunk
// leaning forward to keep balance.
void squat(Pose* p, double depth, const Body& body) {
  const double thigh = body.thigh, shin = body.shin;
  const double lean_deg = 50 * depth / 0.45;
  depth *= body.leg_scale;
  const double reach = std::clamp(thigh + shin - depth, std::abs(thigh - shin) + 0.05, thigh + shin);
  const double alpha = std::acos(std::clamp((thigh * thigh + reach * reach - shin * shin) / (2 * thigh * reach), -1.0, 1.0));
  const double beta = std::acos(std::clamp((shin * shin + reach * reach - thigh * thigh) / (2 * shin * reach), -1.0, 1.0));
  for (int hip : {kLHip, kRHip}) {
    p->rotation[hip] = flex(alpha / kDeg);
    p->rotation[hip + 1] = flex(-(alpha + beta) / kDeg);  // knee folds backwards
    p->rotation[hip + 2] = flex(beta / kDeg);             // foot back to flat
  }
  p->root_offset.z() -= depth;
  p->rotation[kSpine] = lean(lean_deg) * p->rotation[kSpine];
}

// Breathing and a slow shift of weight from foot to foot, feet planted.
Pose idle(double t, const Body& body) {
  Pose p;
  const double breath = std::sin(2 * M_PI * t / 4.0 * 2);  // two breaths per loop
  const double shift = std::sin(2 * M_PI * t / 4.0);
  const double dx = 0.035 * shift;
  p.root_offset = Vector3d(dx, 0, -0.004 * std::abs(shift));
  const double hip = std::asin(dx / (body.thigh + body.shin)) / kDeg;  // legs lean to keep the feet put
  for (int h : {kLHip, kRHip}) {
    p.rotation[h] = rotY(hip);
    p.rotation[h + 2] = rotY(-hip);
  }
  p.rotation[kSpine] = rotY(-1.5 * hip);  // the trunk counters the hips
  p.rotation[kChest] = lean(-2.5 * breath);
  p.rotation[kNeck] = rotY(0.8 * hip) * lean(1.5 * breath);
  for (int side = 0; side < 2; ++side) {
    const int sh = side == 0 ? kLShoulder : kRShoulder;
    p.rotation[sh] = abduct(side, -14 + 2 * breath) * flex(3);
    p.rotation[sh + 1] = flex(12);
  }
  return p;
}

// Marching in place: knees lifted high in turn, arms swinging against the legs.
Pose walk(double t, const Body&) {
  Pose p;
  const double phase = 2 * M_PI * t / 1.0;
  const double s = std::sin(phase);
  const double lift[2] = {std::max(0.0, s), std::max(0.0, -s)};
  for (int side = 0; side < 2; ++side) {
    const int hip = side == 0 ? kLHip : kRHip;
    const double l = smooth(lift[side]);
    p.rotation[hip] = flex(75 * l);
    p.rotation[hip + 1] = flex(-100 * l);
    p.rotation[hip + 2] = flex(-12 * l);
    const int sh = side == 0 ? kLShoulder : kRShoulder;
    const double swing = 42 * (side == 0 ? -s : s);  // opposite to the leg on this side
    p.rotation[sh] = flex(swing) * abduct(side, -16);
    p.rotation[sh + 1] = flex(85);
  }
  p.root_offset = Vector3d(0.012 * std::sin(phase), 0, -0.015 * std::abs(s) + 0.01);
  p.rotation[kSpine] = rotZ(6 * s) * lean(4);
  p.rotation[kChest] = rotZ(-9 * s);
  p.rotation[kNeck] = rotZ(3 * s);
  return p;
}

// The right hand raised above the head waving side to side; the body leans away a little.
Pose wave(double t, const Body&) {
  Pose p;
  const double up = ramp(t, 0.0, 0.35) * (1 - ramp(t, 1.75, 2.1));
  const double w = std::sin(2 * M_PI * 2.5 * (t - 0.35)) * ramp(t, 0.3, 0.5);
  p.rotation[kRShoulder] = abduct(1, 85 * up) * flex(15 * up);
  p.rotation[kRElbow] = abduct(1, (70 + 22 * w) * up);
  p.rotation[kRWrist] = abduct(1, 15 * w * up);
  p.rotation[kLShoulder] = abduct(0, -16) * flex(5);
  p.rotation[kLElbow] = flex(20);
  p.rotation[kSpine] = rotY(6 * up);  // top towards +X, away from the raised right arm
  p.rotation[kChest] = rotZ(-8 * up);
  p.rotation[kHead] = rotZ(-18 * up) * rotY(-6 * up);
  p.root_offset.x() = -0.02 * up;
  return p;
}

// Crouch, spring up with the arms thrown overhead, fly, land soft, stand.
Pose jump(double t, const Body& body) {
  Pose p;
  const double t_off = 0.55, t_land = 1.0;
  double depth = 0;
  if (t < 0.4) depth = 0.22 * ramp(t, 0.0, 0.4);
  else if (t < t_off) depth = 0.22 * (1 - ramp(t, 0.4, t_off));
  else if (t < t_land) depth = 0;
  else depth = 0.2 * ramp(t, t_land, 1.15) * (1 - ramp(t, 1.2, 1.6));
  squat(&p, depth, body);
  double arms = 0;  // 0 hanging back, 1 overhead
  if (t < 0.4) arms = -0.35 * ramp(t, 0.0, 0.4);
  else if (t < t_land) arms = -0.35 + 1.35 * ramp(t, 0.4, 0.65);
  else arms = 1.0 - ramp(t, t_land, 1.5);
  for (int side = 0; side < 2; ++side) {
    const int sh = side == 0 ? kLShoulder : kRShoulder;
    p.rotation[sh] = flex(150 * arms) * abduct(side, -10);
    p.rotation[sh + 1] = flex(15);
  }
  if (t >= t_off && t < t_land) {
    const double u = (t - t_off) / (t_land - t_off);
    p.root_offset.z() += 0.32 * 4 * u * (1 - u);  // ballistic: up 32 cm at the top
    const double tuck = std::sin(M_PI * u);        // knees pulled up in flight
    for (int hip : {kLHip, kRHip}) {
      p.rotation[hip] = flex(35 * tuck);
      p.rotation[hip + 1] = flex(-60 * tuck);
      p.rotation[hip + 2] = flex(-25 * tuck);  // toes point down
    }
  }
  return p;
}

// Down into a deep squat with the arms reaching forward, hold, and back up.
Pose crouch(double t, const Body& body) {
  Pose p;
  const double down = ramp(t, 0.0, 1.0) * (1 - ramp(t, 1.8, 2.8));
  squat(&p, 0.45 * down, body);
  for (int side = 0; side < 2; ++side) {
    const int sh = side == 0 ? kLShoulder : kRShoulder;
    p.rotation[sh] = flex(80 * down) * abduct(side, -12);
    p.rotation[sh + 1] = flex(20 * down);
  }
  p.rotation[kNeck] = lean(-25 * down);  // eyes stay ahead while the trunk leans
  return p;
}

}  // namespace

const std::vector<Motion>& motions() {
  static const std::vector<Motion> all = {
      {"idle", 4.0, &idle}, {"walk", 1.0, &walk}, {"wave", 2.2, &wave},
      {"jump", 1.6, &jump}, {"crouch", 3.0, &crouch}};
  return all;
}

}  // namespace mugen::studio::builtin
