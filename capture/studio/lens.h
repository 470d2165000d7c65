// How the studio's vertex shaders apply a camera's lens distortion (OpenCV k1 k2 p1 p2 k3) to
// every vertex, and where that polynomial stops being usable.
//
// The polynomial is only a model of the lens over the image: far outside it, r_d(r) turns back
// (barrel distortion) and would fold distant geometry into the picture. Past `r_max` (a margin
// beyond the image corners, below any fold), the shaders continue with the radial scale at r_max,
// which is a plain pinhole with a scaled focal length: projective, so GL's clipping stays right
// even for vertices behind the camera.
#pragma once

#include "core/camera.h"

namespace mugen::studio {

struct LensLimits {
  double r_corner = 0;  // largest undistorted normalized radius of the image's corners
  double r_max = 0;     // where the shaders switch to the pinhole continuation
  double scale_at_max = 1;  // r_d / r at r_max: the continuation's focal scale
};

// Throws mugen::Error naming the camera when its distortion folds inside the image (r_d(r) not
// increasing up to the corners): no renderer could draw such a lens.
LensLimits lensLimits(const Camera& cam);

// The same mapping the shaders use: camera-frame point -> pixel (OpenCV centre convention).
// Equal to Camera::project for points that project within r_max.
Eigen::Vector2d shaderProject(const Camera& cam, const LensLimits& limits,
                              const Eigen::Vector3d& p_cam);

}  // namespace mugen::studio
