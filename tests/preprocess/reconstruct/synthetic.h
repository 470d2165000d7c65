// Small synthetic scenes for the reconstruction tests: cameras on a ring looking at the origin,
// and exact silhouettes of spheres rendered by ray casting.
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <vector>

#include "core/camera.h"
#include "preprocess/reconstruct/mask.h"

namespace mugen::test {

struct Sphere {
  Eigen::Vector3d centre;
  double radius;
};

inline Camera lookAtCamera(const std::string& name, const Eigen::Vector3d& eye,
                           const Eigen::Vector3d& target, int w, int h, double f) {
  Camera c;
  c.name = name;
  c.width = w;
  c.height = h;
  c.fx = c.fy = f;
  c.cx = (w - 1) / 2.0;
  c.cy = (h - 1) / 2.0;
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
