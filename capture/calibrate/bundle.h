// Joint bundle adjustment of a rig and the board poses it saw, on Ceres: Levenberg-Marquardt
// over every camera's pose (and optionally its intrinsics) and every board pose, with analytic
// Jacobians (projectWithJacobians) and the board poses eliminated by a Schur complement (each
// board pose couples only with the cameras that saw it). Board poses marked fixed (the floor
// pose) hold the world frame; the known square size holds the scale.
#pragma once

#include <Eigen/Geometry>
#include <vector>

#include "core/camera.h"

namespace mugen::calib {

struct BundleObservation {
  int camera = 0;
  int board = 0;
  std::vector<Eigen::Vector2d> pixels;  // one per board point, board point order
};

struct BundleProblem {
  std::vector<Camera> cameras;                      // initial values, refined in place
  std::vector<Eigen::Isometry3d> world_from_board;  // initial values, refined in place
  std::vector<bool> board_fixed;                    // same size as world_from_board
  std::vector<Eigen::Vector3d> board_points;        // board frame, metres
  std::vector<BundleObservation> observations;
};

// Which of each camera's intrinsics the adjustment may change (its pose always).
enum class RefineIntrinsics { kNone = 6, kPinhole = 10, kAll = 15 };  // value: parameters

struct BundleOptions {
  // kPinhole: fx fy cx cy; kAll adds k1 k2 p1 p2 k3 (board views in a calibration take rarely
  // reach the image corners, so distortion is better left to the intrinsics step).
  RefineIntrinsics refine = RefineIntrinsics::kPinhole;
  int max_iterations = 100;
  double relative_tolerance = 1e-12;  // stop when the cost falls by less than this fraction
};

struct BundleResult {
  int iterations = 0;
  double initial_rms_px = 0, final_rms_px = 0;
  bool converged = false;
};

// Throws mugen::Error when the problem is malformed (indices out of range, sizes disagree) or
// the solver fails (a camera or board pose no observation constrains).
BundleResult bundleAdjust(BundleProblem& problem, const BundleOptions& options = {});

// Residual Jacobian of one corner, exposed for tests: d(pixel)/d(camera params) (2x15: rotation
// increment, translation increment, fx fy cx cy k1 k2 p1 p2 k3) and d(pixel)/d(board params)
// (2x6: rotation increment, translation increment), rotation increments applied on the left.
void projectWithJacobians(const Camera& cam, const Eigen::Isometry3d& world_from_board,
                          const Eigen::Vector3d& point, Eigen::Vector2d* pixel,
                          Eigen::Matrix<double, 2, 15>* d_camera,
                          Eigen::Matrix<double, 2, 6>* d_board);

// exp of a rotation vector (Rodrigues), exact for any angle.
Eigen::Matrix3d rotationExp(const Eigen::Vector3d& w);

}  // namespace mugen::calib
