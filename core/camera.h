// A calibrated pinhole camera with OpenCV's 5-coefficient lens distortion (k1 k2 p1 p2 k3).
// World frame: metres, right-handed, +Z up. Camera frame: OpenCV (x right, y down, z forward).
// OpenCV conversions live in core/camera_cv.h so that this header stays light.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>

namespace mugen {

struct Distortion {
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;
  bool isZero() const { return k1 == 0 && k2 == 0 && p1 == 0 && p2 == 0 && k3 == 0; }
};

struct Camera {
  std::string name;    // unique within a rig, e.g. "cam03"
  std::string serial;  // device serial or address where known; may be empty
  int width = 0, height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  Distortion distortion;
  Eigen::Isometry3d cam_from_world = Eigen::Isometry3d::Identity();

  Eigen::Matrix3d K() const;
  Eigen::Vector3d center() const;  // camera centre in the world
  Eigen::Isometry3d world_from_cam() const { return cam_from_world.inverse(); }

  // Normalized image coordinates (x/z, y/z) <-> distorted normalized coordinates.
  Eigen::Vector2d distort(const Eigen::Vector2d& undistorted) const;
  // Iterative inverse of distort(); converges to 1e-12 for the distortions real lenses have.
  Eigen::Vector2d undistort(const Eigen::Vector2d& distorted) const;

  // World point -> pixel (with distortion). Returns false when the point is behind the camera
  // (z <= 0); *px is still written in that case only if z != 0.
  bool project(const Eigen::Vector3d& p_world, Eigen::Vector2d* px) const;
  Eigen::Vector2d project(const Eigen::Vector3d& p_world) const;  // no visibility check
  // Pixel -> unit ray direction in the world, starting at center().
  Eigen::Vector3d unprojectRay(const Eigen::Vector2d& px) const;
  // Pixel + depth along the camera's z axis -> world point.
  Eigen::Vector3d unproject(const Eigen::Vector2d& px, double depth) const;

  bool inImage(const Eigen::Vector2d& px, double margin = 0) const {
    return px.x() >= -margin && px.y() >= -margin && px.x() < width + margin &&
           px.y() < height + margin;
  }

  // Throws mugen::Error naming `where` and the field when anything is non-finite, the size or
  // focal length is not positive, or the rotation is not orthonormal with det +1.
  void validate(const std::string& where) const;
};

}  // namespace mugen
