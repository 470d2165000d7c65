#include "capture/studio/rig_builder.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "core/error.h"

namespace mugen::studio {

Rig makeRingRig(const RingRigSpec& s) {
  MUGEN_CHECK(s.cameras >= 1 && s.cameras <= 64, "ring rig", "camera count " << s.cameras);
  MUGEN_CHECK(s.width > 0 && s.height > 0, "ring rig", "image size " << s.width << "x" << s.height);
  MUGEN_CHECK(s.hfov_deg > 1 && s.hfov_deg < 170, "ring rig", "hfov " << s.hfov_deg);
  MUGEN_CHECK(s.ring_radius_m > 0.1 && s.camera_height_m > 0, "ring rig",
              "ring radius " << s.ring_radius_m << ", height " << s.camera_height_m);
  Rig rig;
  rig.name = s.name;
  const double f = s.width / 2.0 / std::tan(s.hfov_deg * M_PI / 360.0);
  const Eigen::Vector3d target(s.centre.x(), s.centre.y(), s.aim_height_m);
  for (int i = 0; i < s.cameras; ++i) {
    const double az = (s.first_azimuth_deg + 360.0 * i / s.cameras) * M_PI / 180.0;
    const Eigen::Vector3d c(s.centre.x() + s.ring_radius_m * std::cos(az),
                            s.centre.y() + s.ring_radius_m * std::sin(az), s.camera_height_m);
    // OpenCV axes: z towards the target, x to the right of the view (z x up), y down.
    const Eigen::Vector3d z = (target - c).normalized();
    const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
    const Eigen::Vector3d y = z.cross(x);
    Eigen::Matrix3d world_from_cam;
    world_from_cam << x, y, z;
    Camera cam;
    char name[16];
    std::snprintf(name, sizeof name, "cam%02d", i);
    cam.name = name;
    cam.serial = std::string("sim:") + name;
    cam.width = s.width;
    cam.height = s.height;
    cam.fx = cam.fy = f;
    cam.cx = (s.width - 1) / 2.0;
    cam.cy = (s.height - 1) / 2.0;
    cam.distortion = s.distortion;
    Eigen::Isometry3d w = Eigen::Isometry3d::Identity();
    w.linear() = world_from_cam;
    w.translation() = c;
    cam.cam_from_world = w.inverse();
    rig.cameras.push_back(cam);
  }
  rig.capture_volume = Eigen::AlignedBox3d(
      Eigen::Vector3d(s.centre.x() - s.volume_half_m, s.centre.y() - s.volume_half_m, 0),
      Eigen::Vector3d(s.centre.x() + s.volume_half_m, s.centre.y() + s.volume_half_m,
                      s.volume_top_m));
  rig.validate("ring rig " + s.name);
  return rig;
}

void checkRigSeesVolume(const Rig& rig, const Eigen::AlignedBox3d& volume,
                        const std::string& where) {
  MUGEN_CHECK(!volume.isEmpty(), where, "the capture volume is empty");
  for (const Camera& cam : rig.cameras) {
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3d corner = volume.corner(static_cast<Eigen::AlignedBox3d::CornerType>(k));
      Eigen::Vector2d px;
      const bool in_front = cam.project(corner, &px);
      if (in_front && cam.inImage(px)) continue;
      std::ostringstream why;
      why << "camera " << cam.name << " does not see the capture volume: its corner ("
          << corner.x() << ", " << corner.y() << ", " << corner.z() << ") ";
      if (!in_front)
        why << "is behind the camera";
      else
        why << "projects to pixel (" << px.x() << ", " << px.y() << "), outside the "
            << cam.width << "x" << cam.height << " image";
      throw Error(where, why.str());
    }
  }
}

}  // namespace mugen::studio
