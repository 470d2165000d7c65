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
  MUGEN_CHECK(!s.ring_radii_m.empty() && !s.camera_heights_m.empty() && !s.aim_heights_m.empty(),
              "ring rig", "needs at least one ring radius, one camera height and one aim height");
  for (double r : s.ring_radii_m)
    MUGEN_CHECK(r > 0.1, "ring rig", "ring radius " << r << " m (at least 0.1 m)");
  MUGEN_CHECK(s.azimuths_deg.empty() || int(s.azimuths_deg.size()) == s.cameras, "ring rig",
              s.azimuths_deg.size() << " azimuths for " << s.cameras
                                    << " cameras (give one per camera, or none)");
  for (double h : s.camera_heights_m)
    MUGEN_CHECK(h > 0, "ring rig", "camera height " << h << " m is not above the floor");
  Rig rig;
  rig.name = s.name;
  const double f = s.width / 2.0 / std::tan(s.hfov_deg * M_PI / 360.0);
  for (int i = 0; i < s.cameras; ++i) {
    const double az = (s.azimuths_deg.empty() ? s.first_azimuth_deg + 360.0 * i / s.cameras
                                              : s.azimuths_deg[i]) *
                      M_PI / 180.0;
    const double radius = s.ring_radii_m[i % s.ring_radii_m.size()];
    const double height = s.camera_heights_m[i % s.camera_heights_m.size()];
    const Eigen::Vector3d target(s.centre.x(), s.centre.y(),
                                 s.aim_heights_m[i % s.aim_heights_m.size()]);
    const Eigen::Vector3d c(s.centre.x() + radius * std::cos(az),
                            s.centre.y() + radius * std::sin(az), height);
    // A camera aimed straight up or down has no upright image orientation.
    MUGEN_CHECK((target - c).head<2>().norm() > 1e-3 * (target - c).norm(), "ring rig",
                "camera " << i << " would look straight up or down");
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

namespace {

void checkRigSeesPoints(const Rig& rig, const std::vector<Eigen::Vector3d>& points,
                        const std::string& what, const std::string& where) {
  for (const Camera& cam : rig.cameras)
    for (const Eigen::Vector3d& p : points) {
      Eigen::Vector2d px;
      const bool in_front = cam.project(p, &px);
      if (in_front && cam.inImage(px)) continue;
      std::ostringstream why;
      why << "camera " << cam.name << " does not see " << what << " (" << p.x() << ", " << p.y()
          << ", " << p.z() << ") ";
      if (!in_front)
        why << "is behind the camera";
      else
        why << "projects to pixel (" << px.x() << ", " << px.y() << "), outside the "
            << cam.width << "x" << cam.height << " image";
      throw Error(where, why.str());
    }
}

}  // namespace

void checkRigSeesBox(const Rig& rig, const Eigen::AlignedBox3d& box, const std::string& where) {
  MUGEN_CHECK(!box.isEmpty(), where, "the box to be seen is empty");
  std::vector<Eigen::Vector3d> corners;
  for (int k = 0; k < 8; ++k)
    corners.push_back(box.corner(static_cast<Eigen::AlignedBox3d::CornerType>(k)));
  checkRigSeesPoints(rig, corners, "the whole box: its corner", where);
}

void checkRigSeesVolume(const Rig& rig, const Eigen::AlignedBox3d& volume,
                        const std::string& where) {
  MUGEN_CHECK(!volume.isEmpty(), where, "the capture volume is empty");
  // The rims of the upright (elliptic) cylinder inscribed in the box. Both rims inside the
  // image put the whole cylinder there: its picture is the convex hull of theirs (a pinhole
  // maps the cylinder's convex hull to a convex set; the studio lenses' slight barrel keeps
  // that within a small fraction of a pixel), and the image is convex. The rims are sampled
  // every 3.75 degrees: a chord of a 1 m radius strays 0.5 mm from its arc.
  const Eigen::Vector3d c = volume.center(), half = volume.sizes() / 2;
  std::vector<Eigen::Vector3d> rims;
  for (int k = 0; k < 96; ++k) {
    const double a = 2 * M_PI * k / 96;
    for (double z : {volume.min().z(), volume.max().z()})
      rims.emplace_back(c.x() + half.x() * std::cos(a), c.y() + half.y() * std::sin(a), z);
  }
  checkRigSeesPoints(rig, rims, "the capture volume: the point", where);
}

}  // namespace mugen::studio
