#include "core/camera.h"

#include <cmath>
#include <sstream>

#include "core/error.h"

namespace mugen {

Eigen::Matrix3d Camera::K() const {
  Eigen::Matrix3d k;
  k << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  return k;
}

Eigen::Vector3d Camera::center() const { return world_from_cam().translation(); }

Eigen::Vector2d Camera::distort(const Eigen::Vector2d& u) const {
  const Distortion& d = distortion;
  const double x = u.x(), y = u.y();
  const double r2 = x * x + y * y;
  const double radial = 1 + r2 * (d.k1 + r2 * (d.k2 + r2 * d.k3));
  return {x * radial + 2 * d.p1 * x * y + d.p2 * (r2 + 2 * x * x),
          y * radial + d.p1 * (r2 + 2 * y * y) + 2 * d.p2 * x * y};
}

namespace {

// Jacobian of Camera::distort at u, for Newton's method.
Eigen::Matrix2d distortJacobian(const Distortion& d, const Eigen::Vector2d& u) {
  const double x = u.x(), y = u.y();
  const double r2 = x * x + y * y;
  const double radial = 1 + r2 * (d.k1 + r2 * (d.k2 + r2 * d.k3));
  // d(radial)/d(r2)
  const double dradial = d.k1 + r2 * (2 * d.k2 + 3 * r2 * d.k3);
  Eigen::Matrix2d j;
  j(0, 0) = radial + x * dradial * 2 * x + 2 * d.p1 * y + d.p2 * 6 * x;
  j(0, 1) = x * dradial * 2 * y + 2 * d.p1 * x + d.p2 * 2 * y;
  j(1, 0) = y * dradial * 2 * x + d.p1 * 2 * x + 2 * d.p2 * y;
  j(1, 1) = radial + y * dradial * 2 * y + d.p1 * 6 * y + 2 * d.p2 * x;
  return j;
}

}  // namespace

Eigen::Vector2d Camera::undistort(const Eigen::Vector2d& distorted) const {
  if (distortion.isZero()) return distorted;
  // Newton's method converges quadratically from the distorted point itself for every lens
  // whose distortion is a small perturbation of the identity; a damped fixed-point step would
  // need hundreds of iterations for strong barrel distortion.
  Eigen::Vector2d u = distorted;
  Eigen::Vector2d best = u;
  double best_err = (distort(u) - distorted).norm();
  for (int it = 0; it < 50 && best_err > 1e-15; ++it) {
    const Eigen::Vector2d r = distort(u) - distorted;
    const Eigen::Matrix2d j = distortJacobian(distortion, u);
    const double det = j.determinant();
    if (!std::isfinite(det) || std::abs(det) < 1e-12) break;
    u -= j.inverse() * r;
    const double err = (distort(u) - distorted).norm();
    if (!std::isfinite(err)) break;
    if (err < best_err) {
      best_err = err;
      best = u;
    }
  }
  return best;
}

bool Camera::project(const Eigen::Vector3d& p_world, Eigen::Vector2d* px) const {
  const Eigen::Vector3d p = cam_from_world * p_world;
  if (p.z() != 0) {
    const Eigen::Vector2d d = distort(Eigen::Vector2d(p.x() / p.z(), p.y() / p.z()));
    *px = Eigen::Vector2d(fx * d.x() + cx, fy * d.y() + cy);
  }
  return p.z() > 0;
}

Eigen::Vector2d Camera::project(const Eigen::Vector3d& p_world) const {
  Eigen::Vector2d px(std::nan(""), std::nan(""));
  project(p_world, &px);
  return px;
}

Eigen::Vector3d Camera::unprojectRay(const Eigen::Vector2d& px) const {
  const Eigen::Vector2d u = undistort(Eigen::Vector2d((px.x() - cx) / fx, (px.y() - cy) / fy));
  return (cam_from_world.linear().transpose() * Eigen::Vector3d(u.x(), u.y(), 1)).normalized();
}

Eigen::Vector3d Camera::unproject(const Eigen::Vector2d& px, double depth) const {
  const Eigen::Vector2d u = undistort(Eigen::Vector2d((px.x() - cx) / fx, (px.y() - cy) / fy));
  return world_from_cam() * Eigen::Vector3d(u.x() * depth, u.y() * depth, depth);
}

namespace {

void checkFinite(double v, const std::string& where, const std::string& cam,
                 const char* field) {
  MUGEN_CHECK(std::isfinite(v), where,
              "camera '" << cam << "' field " << field << ": not a finite number (" << v << ")");
}

}  // namespace

void Camera::validate(const std::string& where) const {
  MUGEN_CHECK(!name.empty(), where, "camera has an empty name");
  MUGEN_CHECK(width > 0, where,
              "camera '" << name << "' field width: must be positive (got " << width << ")");
  MUGEN_CHECK(height > 0, where,
              "camera '" << name << "' field height: must be positive (got " << height << ")");
  checkFinite(fx, where, name, "fx");
  checkFinite(fy, where, name, "fy");
  checkFinite(cx, where, name, "cx");
  checkFinite(cy, where, name, "cy");
  MUGEN_CHECK(fx > 0, where,
              "camera '" << name << "' field fx: focal length must be positive (got " << fx
                         << ")");
  MUGEN_CHECK(fy > 0, where,
              "camera '" << name << "' field fy: focal length must be positive (got " << fy
                         << ")");
  checkFinite(distortion.k1, where, name, "distortion.k1");
  checkFinite(distortion.k2, where, name, "distortion.k2");
  checkFinite(distortion.p1, where, name, "distortion.p1");
  checkFinite(distortion.p2, where, name, "distortion.p2");
  checkFinite(distortion.k3, where, name, "distortion.k3");
  const Eigen::Matrix3d r = cam_from_world.linear();
  const Eigen::Vector3d t = cam_from_world.translation();
  MUGEN_CHECK(r.allFinite(), where,
              "camera '" << name << "' field cam_from_world.rotation: not finite");
  MUGEN_CHECK(t.allFinite(), where,
              "camera '" << name << "' field cam_from_world.translation: not finite");
  const double ortho_err = (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  MUGEN_CHECK(ortho_err < 1e-6, where,
              "camera '" << name
                         << "' field cam_from_world.rotation: not orthonormal (|R^T R - I| = "
                         << ortho_err << ")");
  const double det = r.determinant();
  MUGEN_CHECK(det > 0, where,
              "camera '" << name
                         << "' field cam_from_world.rotation: determinant is " << det
                         << ", not +1 (a reflection)");
}

}  // namespace mugen
