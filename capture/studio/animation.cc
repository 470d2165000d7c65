#include "capture/studio/animation.h"

#include <algorithm>
#include <cmath>

namespace mugen::studio {
namespace {

// The key interval holding t (clamped): keys i and i+1 and the fraction u in [0, 1] between.
struct Bracket {
  size_t i = 0;
  double u = 0;
  double dt = 0;
};

Bracket bracket(const std::vector<double>& times, double t) {
  Bracket b;
  if (times.size() < 2 || t <= times.front()) return b;
  if (t >= times.back()) {
    b.i = times.size() - 2;
    b.u = 1;
    b.dt = times.back() - times[b.i];
    return b;
  }
  auto it = std::upper_bound(times.begin(), times.end(), t);
  b.i = static_cast<size_t>(it - times.begin()) - 1;
  b.dt = times[b.i + 1] - times[b.i];
  b.u = b.dt > 0 ? (t - times[b.i]) / b.dt : 0;
  return b;
}

// Value k of key i: cubic-spline tracks store (in-tangent, value, out-tangent) triples.
double keyValue(const KeyframeTrack& tr, size_t key, int k, int part = 1) {
  if (tr.interpolation == Interpolation::kCubicSpline)
    return tr.values[(key * 3 + part) * tr.width + k];
  return tr.values[key * tr.width + k];
}

double hermite(const KeyframeTrack& tr, const Bracket& b, int k) {
  const double u = b.u, u2 = u * u, u3 = u2 * u;
  const double p0 = keyValue(tr, b.i, k, 1), m0 = keyValue(tr, b.i, k, 2) * b.dt;
  const double p1 = keyValue(tr, b.i + 1, k, 1), m1 = keyValue(tr, b.i + 1, k, 0) * b.dt;
  return (2 * u3 - 3 * u2 + 1) * p0 + (u3 - 2 * u2 + u) * m0 + (-2 * u3 + 3 * u2) * p1 +
         (u3 - u2) * m1;
}

}  // namespace

std::vector<double> sampleTrack(const KeyframeTrack& tr, double t) {
  std::vector<double> out(tr.width, 0.0);
  if (tr.times.empty()) return out;
  const Bracket b = bracket(tr.times, t);
  const bool single = tr.times.size() < 2;
  for (int k = 0; k < tr.width; ++k) {
    if (single) {
      out[k] = keyValue(tr, 0, k);
    } else if (tr.interpolation == Interpolation::kStep) {
      out[k] = keyValue(tr, b.u >= 1 ? b.i + 1 : b.i, k);
    } else if (tr.interpolation == Interpolation::kCubicSpline) {
      out[k] = hermite(tr, b, k);
    } else {
      out[k] = (1 - b.u) * keyValue(tr, b.i, k) + b.u * keyValue(tr, b.i + 1, k);
    }
  }
  return out;
}

Eigen::Quaterniond sampleRotation(const KeyframeTrack& tr, double t) {
  if (tr.times.empty() || tr.width != 4) return Eigen::Quaterniond::Identity();
  auto key = [&](size_t i) {
    Eigen::Quaterniond q(keyValue(tr, i, 3), keyValue(tr, i, 0), keyValue(tr, i, 1),
                         keyValue(tr, i, 2));
    return q.normalized();
  };
  if (tr.times.size() < 2) return key(0);
  const Bracket b = bracket(tr.times, t);
  if (tr.interpolation == Interpolation::kStep) return key(b.u >= 1 ? b.i + 1 : b.i);
  if (tr.interpolation == Interpolation::kCubicSpline) {
    Eigen::Quaterniond q(hermite(tr, b, 3), hermite(tr, b, 0), hermite(tr, b, 1),
                         hermite(tr, b, 2));
    return q.norm() > 0 ? q.normalized() : key(b.i);
  }
  // Eigen's slerp takes the shorter arc, as glTF asks.
  return key(b.i).slerp(b.u, key(b.i + 1));
}

double loopTime(double t, double duration) {
  if (!(duration > 0) || !std::isfinite(t)) return 0;
  double r = std::fmod(t, duration);
  if (r < 0) r += duration;
  return r;
}

}  // namespace mugen::studio
