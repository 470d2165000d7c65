// Small synthetic scenes for the reconstruction tests: cameras on a ring looking at the origin,
// and exact silhouettes of spheres rendered by ray casting.
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <vector>

#include "core/camera.h"
#include "preprocess/reconstruct/mask.h"
#include "tests/support/cameras.h"

namespace mugen::test {

struct Sphere {
  Eigen::Vector3d centre;
  double radius;
};

inline Camera lookAtCamera(const std::string& name, const Eigen::Vector3d& eye,
                           const Eigen::Vector3d& target, int w, int h, double f) {
  Camera c = test::pinholeCamera(name, w, h, f, f, (w - 1) / 2.0, (h - 1) / 2.0);
  const Eigen::Vector3d fwd = (target - eye).normalized();
  Eigen::Vector3d up(0, 0, 1);
  if (std::abs(fwd.dot(up)) > 0.99) up = Eigen::Vector3d(0, 1, 0);
  const Eigen::Vector3d right = fwd.cross(up).normalized();
  const Eigen::Vector3d down = fwd.cross(right);
  Eigen::Matrix3d R;
  R.row(0) = right;
  R.row(1) = down;
  R.row(2) = fwd;
  c.cam_from_world.linear() = R;
  c.cam_from_world.translation() = -R * eye;
  return c;
}

// n cameras on a ring of `radius` at height `z`, looking at `target`.
inline std::vector<Camera> ringCameras(int n, double radius, double z,
                                       const Eigen::Vector3d& target, int w, int h, double f) {
  std::vector<Camera> cams;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / n;
    cams.push_back(lookAtCamera("cam" + std::to_string(i),
                                Eigen::Vector3d(radius * std::cos(a), radius * std::sin(a), z),
                                target, w, h, f));
  }
  return cams;
}

// Pixel (x, y) is foreground when its centre's ray hits any sphere.
inline reconstruct::Mask sphereSilhouette(const Camera& cam, const std::vector<Sphere>& spheres) {
  reconstruct::Mask m(cam.width, cam.height);
  const Eigen::Vector3d o = cam.center();
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      const Eigen::Vector3d d = cam.unprojectRay(Eigen::Vector2d(x, y));
      for (const Sphere& s : spheres) {
        const Eigen::Vector3d oc = s.centre - o;
        const double t = oc.dot(d);
        if (t > 0 && (oc - t * d).squaredNorm() <= s.radius * s.radius) {
          m.data[static_cast<size_t>(y) * cam.width + x] = 255;
          break;
        }
      }
    }
  return m;
}

}  // namespace mugen::test

namespace mugen::test {

// A person-sized body (1.75 m, standing at the origin, arms down and out) as a union of balls
// along limb segments: enough like a performer for carving speed and topology.
inline std::vector<Sphere> syntheticPerson() {
  std::vector<Sphere> balls;
  auto limb = [&](Eigen::Vector3d a, Eigen::Vector3d b, double r) {
    const int n = std::max(2, static_cast<int>(std::ceil((b - a).norm() / (r / 3))));
    for (int i = 0; i <= n; ++i) balls.push_back({a + (b - a) * (double(i) / n), r});
  };
  for (double s : {-1.0, 1.0}) {
    limb({s * 0.1, 0, 0.92}, {s * 0.12, 0, 0.1}, 0.07);                  // leg
    limb({s * 0.12, -0.03, 0.05}, {s * 0.12, 0.15, 0.04}, 0.045);        // foot
    limb({s * 0.2, 0, 1.42}, {s * 0.42, 0, 1.12}, 0.05);                 // upper arm
    limb({s * 0.42, 0, 1.12}, {s * 0.52, 0.12, 0.88}, 0.04);             // forearm
  }
  limb({0, 0, 0.95}, {0, 0, 1.42}, 0.16);  // torso
  limb({0, 0, 1.42}, {0, 0, 1.55}, 0.06);  // neck
  balls.push_back({{0, 0, 1.65}, 0.11});   // head
  return balls;
}

// The same as sphereSilhouette, visiting only each ball's projected box: fast for many balls.
inline reconstruct::Mask ballsSilhouette(const Camera& cam, const std::vector<Sphere>& balls) {
  reconstruct::Mask m(cam.width, cam.height);
  const Eigen::Vector3d o = cam.center();
  for (const Sphere& s : balls) {
    const Eigen::Vector3d c = cam.cam_from_world * s.centre;
    if (c.z() <= s.radius) continue;
    Eigen::Vector2d px;
    cam.project(s.centre, &px);
    const double rpx = std::max(cam.fx, cam.fy) * s.radius / std::sqrt(c.z() * c.z() - s.radius * s.radius);
    const int x0 = std::max(0, static_cast<int>(px.x() - 1.3 * rpx - 2));
    const int x1 = std::min(cam.width - 1, static_cast<int>(px.x() + 1.3 * rpx + 2));
    const int y0 = std::max(0, static_cast<int>(px.y() - 1.3 * rpx - 2));
    const int y1 = std::min(cam.height - 1, static_cast<int>(px.y() + 1.3 * rpx + 2));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        uint8_t& v = m.data[static_cast<size_t>(y) * cam.width + x];
        if (v) continue;
        const Eigen::Vector3d d = cam.unprojectRay(Eigen::Vector2d(x, y));
        const Eigen::Vector3d oc = s.centre - o;
        const double t = oc.dot(d);
        if (t > 0 && (oc - t * d).squaredNorm() <= s.radius * s.radius) v = 255;
      }
  }
  return m;
}

}  // namespace mugen::test
