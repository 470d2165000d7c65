// Test helper: a camera from its intrinsics, at the world origin looking down +Z, without
// distortion (tests set the pose and distortion they need).
#pragma once

#include <string>

#include "core/camera.h"

namespace mugen::test {

inline Camera pinholeCamera(const std::string& name, int width, int height, double fx, double fy,
                            double cx, double cy) {
  Camera c;
  c.name = name;
  c.width = width, c.height = height;
  c.fx = fx, c.fy = fy;
  c.cx = cx, c.cy = cy;
  return c;
}

}  // namespace mugen::test
