#include "capture/calibrate/bundle.h"

#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <cmath>
#include <map>
#include <optional>

#include "core/error.h"

namespace mugen::calib {

namespace {

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

using Mat = Eigen::MatrixXd;
using Vec = Eigen::VectorXd;

struct Layout {
  int cam_params = 15;
  std::vector<int> board_index;  // -1 when fixed
  int free_boards = 0;
};

double problemCost(const BundleProblem& p, const std::vector<Camera>& cams,
                   const std::vector<Eigen::Isometry3d>& boards, size_t* count) {
  double cost = 0;
  size_t n = 0;
  for (const BundleObservation& o : p.observations) {
    const Camera& c = cams[o.camera];
    const Eigen::Isometry3d& wb = boards[o.board];
    for (size_t k = 0; k < o.pixels.size(); ++k) {
      const Eigen::Vector2d px = c.project(wb * p.board_points[k]);
      cost += (px - o.pixels[k]).squaredNorm();
      ++n;
    }
  }
  if (count) *count = n;
  return cost;
}

void applyCameraStep(Camera& c, const double* d, int n) {
  c.cam_from_world.linear() =
      rotationExp(Eigen::Vector3d(d[0], d[1], d[2])) * c.cam_from_world.linear();
  c.cam_from_world.translation() += Eigen::Vector3d(d[3], d[4], d[5]);
  if (n < 10) return;
  c.fx += d[6];
  c.fy += d[7];
  c.cx += d[8];
  c.cy += d[9];
  if (n < 15) return;
  c.distortion.k1 += d[10];
  c.distortion.k2 += d[11];
  c.distortion.p1 += d[12];
  c.distortion.p2 += d[13];
  c.distortion.k3 += d[14];
}

void applyBoardStep(Eigen::Isometry3d& wb, const double* d) {
  wb.linear() = rotationExp(Eigen::Vector3d(d[0], d[1], d[2])) * wb.linear();
  wb.translation() += Eigen::Vector3d(d[3], d[4], d[5]);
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

namespace {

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

using Mat6 = Eigen::Matrix<double, 6, 6>;
using Vec6 = Eigen::Matrix<double, 6, 1>;

// Gauss-Newton normal equations: A (cameras, block diagonal), C (free boards, block diagonal),
// B (camera-board coupling), gradients ga and gc.
struct NormalEquations {
  std::vector<Mat> A;
  std::vector<Vec> ga;
  std::vector<Mat6> C;
  std::vector<Vec6> gc;
  std::map<std::pair<int, int>, Mat> B;  // (camera, free board) -> pc x 6
  std::vector<std::vector<std::pair<int, const Mat*>>> by_board;  // free board -> (camera, B)
};

NormalEquations normalEquations(const BundleProblem& p, const Layout& lay) {
  const int nc = static_cast<int>(p.cameras.size());
  const int pc = lay.cam_params;
  NormalEquations ne;
  ne.A.assign(nc, Mat::Zero(pc, pc));
  ne.ga.assign(nc, Vec::Zero(pc));
  ne.C.assign(lay.free_boards, Mat6::Zero());
  ne.gc.assign(lay.free_boards, Vec6::Zero());
  for (const BundleObservation& ob : p.observations) {
    const Camera& cam = p.cameras[ob.camera];
    const int fb = lay.board_index[ob.board];
    Mat* bcb = nullptr;
    if (fb >= 0) {
      auto [itb, fresh] = ne.B.try_emplace({ob.camera, fb});
      if (fresh) itb->second = Mat::Zero(pc, 6);
      bcb = &itb->second;
    }
    for (size_t k = 0; k < ob.pixels.size(); ++k) {
      Eigen::Vector2d px;
      Eigen::Matrix<double, 2, 15> jc;
      Eigen::Matrix<double, 2, 6> jb;
      projectWithJacobians(cam, p.world_from_board[ob.board], p.board_points[k], &px, &jc, &jb);
      const Eigen::Vector2d r = px - ob.pixels[k];
      const auto jcu = jc.leftCols(pc);
      ne.A[ob.camera].noalias() += jcu.transpose() * jcu;
      ne.ga[ob.camera].noalias() += jcu.transpose() * r;
      if (fb >= 0) {
        ne.C[fb].noalias() += jb.transpose() * jb;
        ne.gc[fb].noalias() += jb.transpose() * r;
        bcb->noalias() += jcu.transpose() * jb;
      }
    }
  }
  ne.by_board.resize(lay.free_boards);
  for (const auto& [key, m] : ne.B) ne.by_board[key.second].push_back({key.first, &m});
  return ne;
}

// The damped step for the cameras, the boards eliminated by a Schur complement; c_inv receives
// the damped board blocks' inverses for the back-substitution. nullopt when singular.
std::optional<Vec> cameraStep(const NormalEquations& ne, const Layout& lay, double lambda,
                              std::vector<Mat6>* c_inv) {
  const int nc = static_cast<int>(ne.A.size());
  const int pc = lay.cam_params;
  Mat S = Mat::Zero(nc * pc, nc * pc);
  Vec rhs(nc * pc);
  for (int c = 0; c < nc; ++c) {
    Mat a = ne.A[c];
    for (int i = 0; i < pc; ++i) a(i, i) += lambda * std::max(a(i, i), 1e-12);
    S.block(c * pc, c * pc, pc, pc) = a;
    rhs.segment(c * pc, pc) = -ne.ga[c];
  }
  c_inv->assign(lay.free_boards, Mat6::Zero());
  for (int b = 0; b < lay.free_boards; ++b) {
    Mat6 cb = ne.C[b];
    for (int i = 0; i < 6; ++i) cb(i, i) += lambda * std::max(cb(i, i), 1e-12);
    Eigen::LDLT<Mat6> ldlt(cb);
    if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().array() > 0).all()) return std::nullopt;
    (*c_inv)[b] = ldlt.solve(Mat6::Identity());
    for (const auto& [ci, bi] : ne.by_board[b]) {
      const Mat bc_cinv = *bi * (*c_inv)[b];
      rhs.segment(ci * pc, pc) += bc_cinv * ne.gc[b];  // -(-B C^-1 (-gb))
      for (const auto& [cj, bj] : ne.by_board[b])
        S.block(ci * pc, cj * pc, pc, pc).noalias() -= bc_cinv * bj->transpose();
    }
  }
  Eigen::LDLT<Mat> ldlt(S);
  if (ldlt.info() != Eigen::Success) return std::nullopt;
  Vec dc = ldlt.solve(rhs);
  if (!dc.allFinite()) return std::nullopt;
  return dc;
}

// Applies the camera step and the back-substituted board step db = C^-1 (-gb - B^T dc) to
// copies of the problem's cameras and boards.
void trialStep(const BundleProblem& p, const Layout& lay, const NormalEquations& ne,
               const std::vector<Mat6>& c_inv, const Vec& dc, std::vector<Camera>* cams,
               std::vector<Eigen::Isometry3d>* boards) {
  const int pc = lay.cam_params;
  *cams = p.cameras;
  *boards = p.world_from_board;
  for (size_t c = 0; c < cams->size(); ++c) applyCameraStep((*cams)[c], dc.data() + c * pc, pc);
  for (size_t b = 0; b < boards->size(); ++b) {
    const int fb = lay.board_index[b];
    if (fb < 0) continue;
    Vec6 g = -ne.gc[fb];
    for (const auto& [ci, bi] : ne.by_board[fb]) g -= bi->transpose() * dc.segment(ci * pc, pc);
    const Vec6 db = c_inv[fb] * g;
    applyBoardStep((*boards)[b], db.data());
  }
}

}  // namespace

BundleResult bundleAdjust(BundleProblem& p, const BundleOptions& o) {
  checkProblem(p);
  Layout lay;
  lay.cam_params = static_cast<int>(o.refine);
  lay.board_index.assign(p.world_from_board.size(), -1);
  for (size_t b = 0; b < p.world_from_board.size(); ++b)
    if (!p.board_fixed[b]) lay.board_index[b] = lay.free_boards++;

  BundleResult res;
  size_t n_res = 0;
  double cost = problemCost(p, p.cameras, p.world_from_board, &n_res);
  MUGEN_CHECK(n_res > 0 && std::isfinite(cost), "bundle adjustment",
              "the initial reprojection error is not finite (a board behind a camera?)");
  res.initial_rms_px = std::sqrt(cost / n_res);
  double lambda = 1e-4;
  for (int it = 0; it < o.max_iterations && !res.converged; ++it) {
    res.iterations = it + 1;
    const NormalEquations ne = normalEquations(p, lay);
    // Levenberg-Marquardt: raise the damping until a step lowers the cost.
    for (bool accepted = false; !accepted;) {
      std::vector<Mat6> c_inv;
      const std::optional<Vec> dc = cameraStep(ne, lay, lambda, &c_inv);
      if (!dc) {
        lambda *= 10;
        MUGEN_CHECK(lambda < 1e16, "bundle adjustment",
                    "the normal equations are singular: some camera or board pose is not "
                    "constrained by the observations");
        continue;
      }
      std::vector<Camera> trial_cams;
      std::vector<Eigen::Isometry3d> trial_boards;
      trialStep(p, lay, ne, c_inv, *dc, &trial_cams, &trial_boards);
      const double new_cost = problemCost(p, trial_cams, trial_boards, nullptr);
      if (std::isfinite(new_cost) && new_cost < cost) {
        const double drop = (cost - new_cost) / cost;
        p.cameras = std::move(trial_cams);
        p.world_from_board = std::move(trial_boards);
        cost = new_cost;
        lambda = std::max(lambda / 3, 1e-12);
        accepted = true;
        if (drop < o.relative_tolerance) res.converged = true;
      } else {
        lambda *= 4;
        if (lambda > 1e10) {
          // No step lowers the cost any more: a minimum to machine precision.
          res.converged = true;
          break;
        }
      }
    }
  }
  res.final_rms_px = std::sqrt(cost / n_res);
  return res;
}

}  // namespace mugen::calib
