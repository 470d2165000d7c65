// Keyframe tracks as glTF animation samplers define them: key times, values, and how to
// interpolate between keys. Free functions sample a track at a time; times outside the keys are
// clamped to the first or last key (glTF leaves extrapolation to the player; clamping is what
// three.js and Blender do).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

namespace mugen::studio {

enum class Interpolation { kLinear, kStep, kCubicSpline };

struct KeyframeTrack {
  Interpolation interpolation = Interpolation::kLinear;
  std::vector<double> times;  // strictly increasing seconds
  // width values per key (kCubicSpline: 3 * width per key: in-tangent, value, out-tangent).
  std::vector<double> values;
  int width = 0;  // 3 translation/scale, 4 rotation (x y z w), morph target count for weights

  double startTime() const { return times.empty() ? 0 : times.front(); }
  double endTime() const { return times.empty() ? 0 : times.back(); }
};

// Component-wise interpolation (translation, scale, morph weights): `width` values.
std::vector<double> sampleTrack(const KeyframeTrack& track, double t);
// Rotation tracks: slerp between unit quaternions along the shorter arc (LINEAR), the earlier key
// (STEP), or the Hermite spline renormalised (CUBICSPLINE).
Eigen::Quaterniond sampleRotation(const KeyframeTrack& track, double t);

// t folded into [0, duration): looping playback. duration <= 0 gives 0 (a single-key pose).
double loopTime(double t, double duration);

}  // namespace mugen::studio
