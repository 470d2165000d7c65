#include "capture/studio/lens.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace mugen::studio {

namespace {

double radialFactor(const Distortion& d, double r2) {
  return 1 + r2 * (d.k1 + r2 * (d.k2 + r2 * d.k3));
}

}  // namespace

LensLimits lensLimits(const Camera& cam) {
  LensLimits out;
  // The corners of the image (pixel edges, not centres) in undistorted normalized coordinates.
  const double xs[2] = {-0.5, cam.width - 0.5}, ys[2] = {-0.5, cam.height - 0.5};
  for (double x : xs)
    for (double y : ys) {
      const Eigen::Vector2d d((x - cam.cx) / cam.fx, (y - cam.cy) / cam.fy);
      const Eigen::Vector2d u = cam.undistort(d);
      out.r_corner = std::max(out.r_corner, u.norm());
    }
  // Walk outwards until the radial map stops increasing (a fold) or 1.5x the corner radius.
  const double want = 1.5 * out.r_corner;
  const int steps = 3000;
  double prev = 0, r_ok = want;
  for (int i = 1; i <= steps; ++i) {
    const double r = want * i / steps;
    const double rd = r * radialFactor(cam.distortion, r * r);
    if (!(rd > prev)) {
      r_ok = want * (i - 1) / steps * 0.95;
      break;
    }
    prev = rd;
  }
  MUGEN_CHECK(r_ok > out.r_corner * 1.001, "camera " + cam.name,
              "lens distortion folds back inside the image (radial map stops increasing at r = "
                  << r_ok / 0.95 << ", image corners at r = " << out.r_corner
                  << "): check k1 k2 k3");
  out.r_max = r_ok;
  out.scale_at_max = radialFactor(cam.distortion, r_ok * r_ok);
  return out;
}

Eigen::Vector2d shaderProject(const Camera& cam, const LensLimits& lim,
                              const Eigen::Vector3d& p) {
  const Distortion& k = cam.distortion;
  if (p.z() > 1e-9 && p.head<2>().squaredNorm() < lim.r_max * lim.r_max * p.z() * p.z()) {
    const Eigen::Vector2d n = p.head<2>() / p.z();
    const double r2 = n.squaredNorm();
    const double radial = radialFactor(k, r2);
    const Eigen::Vector2d d(n.x() * radial + 2 * k.p1 * n.x() * n.y() + k.p2 * (r2 + 2 * n.x() * n.x()),
                            n.y() * radial + k.p1 * (r2 + 2 * n.y() * n.y()) + 2 * k.p2 * n.x() * n.y());
    return {cam.fx * d.x() + cam.cx, cam.fy * d.y() + cam.cy};
  }
  const Eigen::Vector2d n = p.head<2>() / p.z() * lim.scale_at_max;
  return {cam.fx * n.x() + cam.cx, cam.fy * n.y() + cam.cy};
}

}  // namespace mugen::studio
