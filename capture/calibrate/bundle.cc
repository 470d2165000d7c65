#include "capture/calibrate/bundle.h"

#include <ceres/ceres.h>

#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <memory>

#include "core/error.h"

namespace mugen::calib {

namespace {

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

using RowMatrix3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

// A pose parameter block: the rotation matrix (row-major, 9) and the translation (3). Its
// tangent is projectWithJacobians' increment: a rotation vector applied on the left, then a
// translation increment, so the analytic Jacobians serve the solver as they are.
class PoseManifold : public ceres::Manifold {
 public:
  int AmbientSize() const override { return 12; }
  int TangentSize() const override { return 6; }

  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override {
    Eigen::Map<RowMatrix3> r(x_plus_delta);
    r = rotationExp(Eigen::Vector3d(delta[0], delta[1], delta[2])) * Eigen::Map<const RowMatrix3>(x);
    for (int i = 0; i < 3; ++i) x_plus_delta[9 + i] = x[9 + i] + delta[3 + i];
    return true;
  }

  // d(exp(w) R)/dw_k at w = 0 is [e_k]x R; the translation passes through.
  bool PlusJacobian(const double* x, double* jacobian) const override {
    Eigen::Map<Eigen::Matrix<double, 12, 6, Eigen::RowMajor>> j(jacobian);
    j.setZero();
    const Eigen::Map<const RowMatrix3> r(x);
    for (int k = 0; k < 3; ++k) {
      const RowMatrix3 d = skew(Eigen::Vector3d::Unit(k)) * r;
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) j(3 * a + b, k) = d(a, b);
    }
    j.block<3, 3>(9, 3).setIdentity();
    return true;
  }

  bool Minus(const double* y, const double* x, double* y_minus_x) const override {
    const Eigen::AngleAxisd aa(Eigen::Matrix3d(Eigen::Map<const RowMatrix3>(y) *
                                               Eigen::Map<const RowMatrix3>(x).transpose()));
    const Eigen::Vector3d w = aa.angle() * aa.axis();
    for (int i = 0; i < 3; ++i) {
      y_minus_x[i] = w[i];
      y_minus_x[3 + i] = y[9 + i] - x[9 + i];
    }
    return true;
  }

  // The pseudo-inverse of PlusJacobian: its rotation columns are orthogonal, each of squared
  // norm 2, so the inverse is their transpose halved.
  bool MinusJacobian(const double* x, double* jacobian) const override {
    Eigen::Matrix<double, 12, 6, Eigen::RowMajor> plus;
    PlusJacobian(x, plus.data());
    Eigen::Map<Eigen::Matrix<double, 6, 12, Eigen::RowMajor>> j(jacobian);
    j = plus.transpose();
    j.topRows<3>() *= 0.5;
    return true;
  }
};

// Intrinsics blocks: fx fy cx cy, and the distortion k1 k2 p1 p2 k3 (apart, so that a block
// held constant costs no derivatives).
constexpr int kPinhole = 4, kDistortion = 5;

struct Blocks {
  std::vector<std::array<double, 12>> cam_pose, board_pose;
  std::vector<std::array<double, kPinhole>> pinhole;
  std::vector<std::array<double, kDistortion>> distortion;
};

std::array<double, 12> poseBlock(const Eigen::Isometry3d& t) {
  std::array<double, 12> b;
  Eigen::Map<RowMatrix3> r(b.data());
  r = t.linear();
  for (int i = 0; i < 3; ++i) b[9 + i] = t.translation()(i);
  return b;
}

Eigen::Isometry3d poseOf(const double* b) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::Map<const RowMatrix3>(b);
  t.translation() = Eigen::Vector3d(b[9], b[10], b[11]);
  return t;
}

void setIntrinsics(Camera& c, const double* k, const double* d) {
  c.fx = k[0], c.fy = k[1], c.cx = k[2], c.cy = k[3];
  c.distortion.k1 = d[0], c.distortion.k2 = d[1], c.distortion.p1 = d[2];
  c.distortion.p2 = d[3], c.distortion.k3 = d[4];
}

// The reprojection residuals of one view of the board (2 per corner), over the camera's pose,
// its pinhole intrinsics, its distortion and the board's pose, with projectWithJacobians'
// derivatives.
class ViewCost : public ceres::CostFunction {
 public:
  ViewCost(const Camera& cam, const BundleObservation& ob, const std::vector<Eigen::Vector3d>& points)
      : cam_(cam), ob_(ob), points_(points) {
    set_num_residuals(static_cast<int>(2 * points.size()));
    *mutable_parameter_block_sizes() = {12, kPinhole, kDistortion, 12};
  }

  bool Evaluate(double const* const* params, double* residuals, double** jacobians) const override {
    Camera cam = cam_;
    cam.cam_from_world = poseOf(params[0]);
    setIntrinsics(cam, params[1], params[2]);
    const Eigen::Isometry3d wb = poseOf(params[3]);
    const bool want = jacobians && (jacobians[0] || jacobians[1] || jacobians[2] || jacobians[3]);
    const int n = num_residuals();
    Eigen::Vector2d px;
    Eigen::Matrix<double, 2, 15> jc;
    Eigen::Matrix<double, 2, 6> jb;
    for (size_t k = 0; k < points_.size(); ++k) {
      projectWithJacobians(cam, wb, points_[k], &px, want ? &jc : nullptr, want ? &jb : nullptr);
      const Eigen::Vector2d r = px - ob_.pixels[k];
      if (!r.allFinite()) return false;
      residuals[2 * k] = r.x();
      residuals[2 * k + 1] = r.y();
      if (!want) continue;
      // The ambient rotation entries: d(pixel)/dR_ab = d(pixel)/d(rotated point)_a * point_b.
      if (jacobians[0]) {
        Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, 12, Eigen::RowMajor>> j(jacobians[0], n, 12);
        const Eigen::Vector3d pw = wb * points_[k];
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) j.block<2, 1>(2 * k, 3 * a + b) = jc.col(3 + a) * pw[b];
        j.block<2, 3>(2 * k, 9) = jc.block<2, 3>(0, 3);
      }
      if (jacobians[1]) {
        Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, kPinhole, Eigen::RowMajor>> j(jacobians[1], n,
                                                                                     kPinhole);
        j.block<2, kPinhole>(2 * k, 0) = jc.block<2, kPinhole>(0, 6);
      }
      if (jacobians[2]) {
        Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, kDistortion, Eigen::RowMajor>> j(jacobians[2], n,
                                                                                        kDistortion);
        j.block<2, kDistortion>(2 * k, 0) = jc.block<2, kDistortion>(0, 10);
      }
      if (jacobians[3]) {
        Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, 12, Eigen::RowMajor>> j(jacobians[3], n, 12);
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) j.block<2, 1>(2 * k, 3 * a + b) = jb.col(3 + a) * points_[k][b];
        j.block<2, 3>(2 * k, 9) = jb.block<2, 3>(0, 3);
      }
    }
    return true;
  }

 private:
  const Camera& cam_;
  const BundleObservation& ob_;
  const std::vector<Eigen::Vector3d>& points_;
};

double problemCost(const BundleProblem& p, size_t* count) {
  double cost = 0;
  size_t n = 0;
  for (const BundleObservation& o : p.observations) {
    const Camera& c = p.cameras[o.camera];
    const Eigen::Isometry3d& wb = p.world_from_board[o.board];
    for (size_t k = 0; k < o.pixels.size(); ++k) {
      cost += (c.project(wb * p.board_points[k]) - o.pixels[k]).squaredNorm();
      ++n;
    }
  }
  if (count) *count = n;
  return cost;
}

// Throws when an index is out of range, sizes disagree, or a camera or board pose has no view.
void checkProblem(const BundleProblem& p) {
  const int nc = static_cast<int>(p.cameras.size());
  const int nb = static_cast<int>(p.world_from_board.size());
  MUGEN_CHECK(nc > 0, "bundle adjustment", "no cameras");
  MUGEN_CHECK(static_cast<int>(p.board_fixed.size()) == nb, "bundle adjustment",
              p.board_fixed.size() << " fixed flags for " << nb << " board poses");
  std::vector<int> cam_obs(nc, 0), board_obs(nb, 0);
  for (const BundleObservation& ob : p.observations) {
    MUGEN_CHECK(ob.camera >= 0 && ob.camera < nc && ob.board >= 0 && ob.board < nb,
                "bundle adjustment", "observation of camera " << ob.camera << ", board " << ob.board
                                                              << " out of range");
    MUGEN_CHECK(ob.pixels.size() == p.board_points.size(), "bundle adjustment",
                "camera " << p.cameras[ob.camera].name << ": " << ob.pixels.size()
                          << " pixels for " << p.board_points.size() << " board points");
    ++cam_obs[ob.camera];
    ++board_obs[ob.board];
  }
  for (int c = 0; c < nc; ++c)
    MUGEN_CHECK(cam_obs[c] > 0, "camera " + p.cameras[c].name,
                "no observation constrains this camera");
  for (int b = 0; b < nb; ++b)
    MUGEN_CHECK(board_obs[b] > 0 || p.board_fixed[b], "bundle adjustment",
                "board pose " << b << " is observed by no camera");
}

// The Ceres problem over `blocks`: one residual block per view; fixed boards and the intrinsics
// the options leave alone are held constant; the boards are eliminated first (Schur).
void buildProblem(const BundleProblem& p, const BundleOptions& o, Blocks& blocks,
                  ceres::Problem& problem, ceres::ParameterBlockOrdering& ordering) {
  for (const BundleObservation& ob : p.observations)
    problem.AddResidualBlock(new ViewCost(p.cameras[ob.camera], ob, p.board_points), nullptr,
                             blocks.cam_pose[ob.camera].data(), blocks.pinhole[ob.camera].data(),
                             blocks.distortion[ob.camera].data(), blocks.board_pose[ob.board].data());
  for (size_t c = 0; c < p.cameras.size(); ++c) {
    problem.SetManifold(blocks.cam_pose[c].data(), new PoseManifold);
    double* k = blocks.pinhole[c].data();
    double* d = blocks.distortion[c].data();
    if (o.refine == RefineIntrinsics::kNone) problem.SetParameterBlockConstant(k);
    if (o.refine != RefineIntrinsics::kAll) problem.SetParameterBlockConstant(d);
    ordering.AddElementToGroup(blocks.cam_pose[c].data(), 1);
    ordering.AddElementToGroup(k, 1);
    ordering.AddElementToGroup(d, 1);
  }
  for (size_t b = 0; b < p.world_from_board.size(); ++b) {
    double* x = blocks.board_pose[b].data();
    if (!problem.HasParameterBlock(x)) continue;  // a fixed board no view sees
    problem.SetManifold(x, new PoseManifold);
    if (p.board_fixed[b]) problem.SetParameterBlockConstant(x);
    ordering.AddElementToGroup(x, 0);
  }
}

}  // namespace

Eigen::Matrix3d rotationExp(const Eigen::Vector3d& w) {
  const double angle = w.norm();
  if (angle < 1e-300) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
}

void projectWithJacobians(const Camera& cam, const Eigen::Isometry3d& world_from_board,
                          const Eigen::Vector3d& point, Eigen::Vector2d* pixel,
                          Eigen::Matrix<double, 2, 15>* d_camera,
                          Eigen::Matrix<double, 2, 6>* d_board) {
  const Eigen::Vector3d rb_x = world_from_board.linear() * point;
  const Eigen::Vector3d pw = rb_x + world_from_board.translation();
  const Eigen::Matrix3d& rc = cam.cam_from_world.linear();
  const Eigen::Vector3d rc_pw = rc * pw;
  const Eigen::Vector3d pc = rc_pw + cam.cam_from_world.translation();
  const double iz = 1.0 / pc.z();
  const double x = pc.x() * iz, y = pc.y() * iz;
  const Distortion& k = cam.distortion;
  const double r2 = x * x + y * y;
  const double radial = 1 + r2 * (k.k1 + r2 * (k.k2 + r2 * k.k3));
  const double xd = x * radial + 2 * k.p1 * x * y + k.p2 * (r2 + 2 * x * x);
  const double yd = y * radial + k.p1 * (r2 + 2 * y * y) + 2 * k.p2 * x * y;
  *pixel = Eigen::Vector2d(cam.fx * xd + cam.cx, cam.fy * yd + cam.cy);
  if (!d_camera && !d_board) return;

  const double dr = k.k1 + r2 * (2 * k.k2 + 3 * r2 * k.k3);
  Eigen::Matrix2d dd;  // d(xd, yd) / d(x, y)
  dd(0, 0) = radial + 2 * x * x * dr + 2 * k.p1 * y + 6 * k.p2 * x;
  dd(0, 1) = 2 * x * y * dr + 2 * k.p1 * x + 2 * k.p2 * y;
  dd(1, 0) = 2 * x * y * dr + 2 * k.p1 * x + 2 * k.p2 * y;
  dd(1, 1) = radial + 2 * y * y * dr + 6 * k.p1 * y + 2 * k.p2 * x;
  Eigen::Matrix<double, 2, 3> dn;  // d(x, y) / d(pc)
  dn << iz, 0, -x * iz, 0, iz, -y * iz;
  const Eigen::Matrix<double, 2, 3> d_pc = Eigen::Vector2d(cam.fx, cam.fy).asDiagonal() * dd * dn;
  if (d_camera) {
    d_camera->block<2, 3>(0, 0) = -d_pc * skew(rc_pw);
    d_camera->block<2, 3>(0, 3) = d_pc;
    auto& j = *d_camera;
    j(0, 6) = xd, j(1, 6) = 0;
    j(0, 7) = 0, j(1, 7) = yd;
    j(0, 8) = 1, j(1, 8) = 0;
    j(0, 9) = 0, j(1, 9) = 1;
    j(0, 10) = cam.fx * x * r2, j(1, 10) = cam.fy * y * r2;
    j(0, 11) = cam.fx * x * r2 * r2, j(1, 11) = cam.fy * y * r2 * r2;
    j(0, 12) = cam.fx * 2 * x * y, j(1, 12) = cam.fy * (r2 + 2 * y * y);
    j(0, 13) = cam.fx * (r2 + 2 * x * x), j(1, 13) = cam.fy * 2 * x * y;
    j(0, 14) = cam.fx * x * r2 * r2 * r2, j(1, 14) = cam.fy * y * r2 * r2 * r2;
  }
  if (d_board) {
    const Eigen::Matrix<double, 2, 3> d_pw = d_pc * rc;
    d_board->block<2, 3>(0, 0) = -d_pw * skew(rb_x);
    d_board->block<2, 3>(0, 3) = d_pw;
  }
}

BundleResult bundleAdjust(BundleProblem& p, const BundleOptions& o) {
  checkProblem(p);
  BundleResult res;
  size_t n_res = 0;
  const double cost = problemCost(p, &n_res);
  MUGEN_CHECK(n_res > 0 && std::isfinite(cost), "bundle adjustment",
              "the initial reprojection error is not finite (a board behind a camera?)");
  res.initial_rms_px = std::sqrt(cost / n_res);

  Blocks blocks;
  for (const Camera& c : p.cameras) {
    blocks.cam_pose.push_back(poseBlock(c.cam_from_world));
    const Distortion& d = c.distortion;
    blocks.pinhole.push_back({c.fx, c.fy, c.cx, c.cy});
    blocks.distortion.push_back({d.k1, d.k2, d.p1, d.p2, d.k3});
  }
  for (const Eigen::Isometry3d& b : p.world_from_board) blocks.board_pose.push_back(poseBlock(b));
  ceres::Problem problem;
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  buildProblem(p, o, blocks, problem, *ordering);

  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_SCHUR;
  so.linear_solver_ordering = ordering;
  so.max_num_iterations = o.max_iterations;
  so.function_tolerance = o.relative_tolerance;
  so.gradient_tolerance = 1e-14;
  so.parameter_tolerance = 1e-14;
  so.num_threads = 1;  // the result must not depend on the thread count
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  MUGEN_CHECK(summary.termination_type != ceres::FAILURE, "bundle adjustment",
              "the solver failed (" << summary.message
                                    << "): some camera or board pose may not be constrained by "
                                       "the observations");

  for (size_t c = 0; c < p.cameras.size(); ++c) {
    p.cameras[c].cam_from_world = poseOf(blocks.cam_pose[c].data());
    setIntrinsics(p.cameras[c], blocks.pinhole[c].data(), blocks.distortion[c].data());
  }
  for (size_t b = 0; b < p.world_from_board.size(); ++b)
    p.world_from_board[b] = poseOf(blocks.board_pose[b].data());
  res.iterations = summary.num_successful_steps + summary.num_unsuccessful_steps;
  res.converged = summary.termination_type == ceres::CONVERGENCE;
  res.final_rms_px = std::sqrt(problemCost(p, nullptr) / n_res);
  return res;
}

}  // namespace mugen::calib
