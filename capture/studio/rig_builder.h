// Virtual studio rigs: cameras on a ring, high on the walls, each aimed at a point above the
// centre of the capture volume. `mugen-capture make-rig` writes these as rig.json.
#pragma once

#include <Eigen/Geometry>
#include <string>

#include "core/rig.h"

namespace mugen::studio {

struct RingRigSpec {
  std::string name = "studio8";
  int cameras = 8;
  double ring_radius_m = 2.1;  // horizontal distance of each camera from the centre
  double camera_height_m = 3.0;
  double aim_height_m = 1.0;   // the cameras look at (centre.x, centre.y, aim_height)
  double first_azimuth_deg = 22.5;  // of camera 0, counter-clockwise from +X
  int width = 1024, height = 768;
  double hfov_deg = 60;
  Distortion distortion = {.k1 = -0.045, .k2 = 0.012, .p1 = 0, .p2 = 0, .k3 = 0};
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  double volume_half_m = 0.55; // capture volume: centre +- half in x and y ...
  double volume_top_m = 1.9;   // ... and 0 .. top in z
};

Rig makeRingRig(const RingRigSpec& spec);

// Throws mugen::Error naming the first camera that does not see the whole box (a corner
// behind it or projecting outside its image, with the pixel) and the rig's file or name.
void checkRigSeesVolume(const Rig& rig, const Eigen::AlignedBox3d& volume,
                        const std::string& where);

}  // namespace mugen::studio
