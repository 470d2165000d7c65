// Virtual studio rigs: cameras on a ring around the capture volume, each at its tier's height
// and aimed at its tier's point above the centre. `mugen-capture make-rig` writes these as
// rig.json; its defaults are config/rig-studio8.json.
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "core/rig.h"

namespace mugen::studio {

struct RingRigSpec {
  std::string name = "studio8";
  int cameras = 8;
  // Camera i stands ring_radii_m[i % size] from the centre, hangs at camera_heights_m[i % size]
  // and looks at (centre, aim_heights_m[i % size]): several values make tiers (high cameras
  // looking down, low ones looking level or up, farther out so that they see the whole volume).
  std::vector<double> ring_radii_m = {2.1};
  std::vector<double> camera_heights_m = {2.8, 2.2};
  std::vector<double> aim_heights_m = {1.3};
  // Camera i's azimuth, degrees counter-clockwise from +X: azimuths_deg[i] when given (one per
  // camera), else first_azimuth_deg + 360 i / cameras.
  std::vector<double> azimuths_deg = {};
  double first_azimuth_deg = 22.5;
  int width = 768, height = 1024;  // portrait: a standing performer is tall, not wide
  double hfov_deg = 61;
  Distortion distortion = {.k1 = -0.045, .k2 = 0.012, .p1 = 0, .p2 = 0, .k3 = 0};
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  double volume_half_m = 0.9;  // capture volume: centre +- half in x and y ...
  double volume_top_m = 2.5;   // ... and 0 .. top in z
};

Rig makeRingRig(const RingRigSpec& spec);

// A capture volume is the box the reconstruction carves; the performer's space inside it is
// the upright cylinder inscribed in the box (a studio marks the circle on its floor), and
// that is what every camera must see whole. The box's corners, outside the circle, may be
// seen by fewer cameras: the carve handles cameras that see part of the box.
// Throws mugen::Error naming the first camera that does not see the whole cylinder (a point
// of its rims behind the camera or projecting outside its image, with the pixel) and the
// rig's file or name.
void checkRigSeesVolume(const Rig& rig, const Eigen::AlignedBox3d& volume,
                        const std::string& where);

// The same for every corner of a box (an actor's bounds, where the rig has no volume).
void checkRigSeesBox(const Rig& rig, const Eigen::AlignedBox3d& box, const std::string& where);

}  // namespace mugen::studio
