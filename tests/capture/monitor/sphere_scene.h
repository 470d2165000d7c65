// A test scene for the monitor: a ring rig of landscape cameras without distortion and, per
// camera, two exact pictures of one Mono8 scene, the empty studio (an 8-pixel checker) and the
// same with a bright sphere in it, worked out per pixel by ray casting. Shared by the monitor's
// unit and daemon tests.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <vector>

#include "capture/studio/rig_builder.h"
#include "core/image.h"
#include "core/rig.h"

namespace mugen::test {

struct SphereScene {
  Rig rig;
  Eigen::Vector3d centre{0.1, -0.05, 1.2};
  double radius = 0.3;
  std::vector<Image> empty, with_sphere;  // per camera
  std::vector<std::vector<uint8_t>> inside;  // per camera, per pixel: the sphere covers it
};

inline SphereScene makeSphereScene(int cameras, int width, int height) {
  SphereScene s;
  studio::RingRigSpec spec;
  spec.cameras = cameras;
  spec.width = width;
  spec.height = height;
  spec.distortion = {};
  s.rig = studio::makeRingRig(spec);
  for (const Camera& cam : s.rig.cameras) {
    Image e;
    e.width = width;
    e.height = height;
    e.format = PixelFormat::kMono8;
    e.data.resize(e.expectedSize());
    Image f = e;
    std::vector<uint8_t> in(e.data.size());
    const Eigen::Vector3d o = cam.center(), oc = o - s.centre;
    const Eigen::Matrix3d world_from_cam = cam.cam_from_world.linear().transpose();
    for (int v = 0; v < height; ++v)
      for (int u = 0; u < width; ++u) {
        const size_t i = static_cast<size_t>(v) * width + u;
        e.data[i] = ((u / 8 + v / 8) & 1) ? 100 : 40;
        const Eigen::Vector3d d =
            (world_from_cam * Eigen::Vector3d((u + 0.5 - cam.cx) / cam.fx, (v + 0.5 - cam.cy) / cam.fy, 1)).normalized();
        const double b = d.dot(oc);
        in[i] = b * b - (oc.squaredNorm() - s.radius * s.radius) >= 0 && b < 0;
        f.data[i] = in[i] ? static_cast<uint8_t>(200 + (u + v) % 16) : e.data[i];
      }
    s.empty.push_back(std::move(e));
    s.with_sphere.push_back(std::move(f));
    s.inside.push_back(std::move(in));
  }
  return s;
}

}  // namespace mugen::test
