#include "capture/calibrate/extrinsics.h"

#include <spdlog/spdlog.h>
#include <tbb/parallel_for.h>

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <optional>
#include <set>
#include <sstream>

#include "core/camera_cv.h"
#include "core/error.h"
#include "core/progress.h"
#include "core/take.h"

namespace mugen::calib {

namespace fs = std::filesystem;

namespace {

struct PnpView {
  int camera = 0;
  uint32_t frame = 0;
  const RigObservation* obs = nullptr;
  Eigen::Isometry3d cam_from_board = Eigen::Isometry3d::Identity();
  double rms_px = 0;
  double area_px = 0;  // of the corner grid's bounding quad, a measure of how well posed
};

std::optional<PnpView> solvePnpView(const Camera& cam, const BoardSpec& board,
                                    const RigObservation& o) {
  std::vector<cv::Point3d> obj;
  std::vector<cv::Point2d> img;
  for (const auto& p : board.objectPoints()) obj.emplace_back(p.x(), p.y(), p.z());
  for (const auto& c : o.corners) img.emplace_back(c.x(), c.y());
  const cv::Mat k = cameraMatrixCv(cam), dist = distCoeffsCv(cam);
  cv::Mat rvec, tvec;
  if (!cv::solvePnP(obj, img, k, dist, rvec, tvec, false, cv::SOLVEPNP_IPPE)) return std::nullopt;
  cv::solvePnPRefineLM(obj, img, k, dist, rvec, tvec);
  PnpView v;
  v.camera = o.camera;
  v.frame = o.frame;
  v.obs = &o;
  cv::Mat r;
  cv::Rodrigues(rvec, r);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) v.cam_from_board.linear()(i, j) = r.at<double>(i, j);
    v.cam_from_board.translation()(i) = tvec.at<double>(i);
  }
  Camera posed = cam;
  posed.cam_from_world = v.cam_from_board;  // "world" = board here
  double sum = 0;
  for (size_t i = 0; i < o.corners.size(); ++i)
    sum += (posed.project(board.corner(static_cast<int>(i))) - o.corners[i]).squaredNorm();
  v.rms_px = std::sqrt(sum / o.corners.size());
  const int n = board.cols, m = board.rows;
  const Eigen::Vector2d a = o.corners[0], b = o.corners[n - 1], c = o.corners[(m - 1) * n + n - 1],
                        d = o.corners[(m - 1) * n];
  auto cross = [](const Eigen::Vector2d& u, const Eigen::Vector2d& w) {
    return u.x() * w.y() - u.y() * w.x();
  };
  v.area_px = 0.5 * std::abs(cross(c - a, d - b));
  if (!v.cam_from_board.matrix().allFinite() || v.cam_from_board.translation().z() <= 0)
    return std::nullopt;
  return v;
}

// Chordal mean of rotations, mean of translations.
Eigen::Isometry3d meanPose(const std::vector<Eigen::Isometry3d>& poses) {
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  for (const auto& p : poses) {
    sum += p.linear();
    t += p.translation();
  }
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(sum, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d r = svd.matrixU() * svd.matrixV().transpose();
  if (r.determinant() < 0) {
    Eigen::Matrix3d u = svd.matrixU();
    u.col(2) *= -1;
    r = u * svd.matrixV().transpose();
  }
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = r;
  out.translation() = t / static_cast<double>(poses.size());
  return out;
}

// Per-view reprojection statistics after the adjustment.
struct ViewError {
  double sum_sq = 0;
  double max = 0;
  size_t n = 0;
};

ViewError viewError(const Camera& cam, const Eigen::Isometry3d& world_from_board,
                    const BoardSpec& board, const RigObservation& o) {
  ViewError e;
  for (size_t i = 0; i < o.corners.size(); ++i) {
    const double d =
        (cam.project(world_from_board * board.corner(static_cast<int>(i))) - o.corners[i]).norm();
    e.sum_sq += d * d;
    e.max = std::max(e.max, d);
    ++e.n;
  }
  return e;
}

}  // namespace

double volumeCoverage(const Camera& cam, const Eigen::AlignedBox3d& v, int steps) {
  int seen = 0, total = 0;
  for (int i = 0; i < steps; ++i)
    for (int j = 0; j < steps; ++j)
      for (int k = 0; k < steps; ++k) {
        const Eigen::Vector3d f(i / (steps - 1.0), j / (steps - 1.0), k / (steps - 1.0));
        const Eigen::Vector3d p = v.min() + f.cwiseProduct(v.sizes());
        Eigen::Vector2d px;
        ++total;
        if (cam.project(p, &px) && cam.inImage(px)) ++seen;
      }
  return total ? static_cast<double>(seen) / total : 0;
}

namespace {

// The views whose board pose their own PnP fit recovered, by camera and by frame set.
struct PosedViews {
  std::vector<std::optional<PnpView>> pnp;  // one per observation; the indexes point here
  std::vector<std::vector<const PnpView*>> by_camera;
  std::map<uint32_t, std::vector<const PnpView*>> by_frame;

  const PnpView* find(int cam, uint32_t frame) const {
    for (const PnpView* v : by_frame.at(frame))
      if (v->camera == cam) return v;
    return nullptr;
  }
};

// shared[a][b]: the frame sets in which cameras a and b both saw the board.
using SharedFrames = std::vector<std::vector<std::vector<uint32_t>>>;

// Step 1: the board's pose in every view, from that view alone; poorly fitting views left out.
PosedViews poseViews(const std::vector<Camera>& intrinsics, const BoardSpec& board,
                     const std::vector<RigObservation>& observations, uint32_t frame_count,
                     const ExtrinsicsOptions& o, ExtrinsicsResult& res) {
  const int nc = static_cast<int>(intrinsics.size());
  PosedViews pv;
  pv.pnp.resize(observations.size());
  tbb::parallel_for(size_t{0}, observations.size(), [&](size_t i) {
    const RigObservation& ob = observations[i];
    if (ob.camera >= 0 && ob.camera < nc && ob.corners.size() == static_cast<size_t>(board.cornerCount()))
      pv.pnp[i] = solvePnpView(intrinsics[ob.camera], board, ob);
  });
  pv.by_camera.resize(nc);
  for (size_t i = 0; i < observations.size(); ++i) {
    const RigObservation& ob = observations[i];
    MUGEN_CHECK(ob.camera >= 0 && ob.camera < nc, "extrinsics",
                "observation of camera index " << ob.camera << " (" << nc << " cameras)");
    MUGEN_CHECK(ob.corners.size() == static_cast<size_t>(board.cornerCount()),
                "camera " + intrinsics[ob.camera].name,
                "frame set " << ob.frame << ": " << ob.corners.size() << " corners, the board has "
                             << board.cornerCount());
    const std::optional<PnpView>& v = pv.pnp[i];
    if (!v || v->rms_px > o.max_pnp_rms_px) {
      ++res.cameras[ob.camera].rejected;
      spdlog::info("camera {}: frame set {}: board pose does not fit ({:.2f} px), view left out",
                   intrinsics[ob.camera].name, ob.frame, v ? v->rms_px : -1.0);
      continue;
    }
    pv.by_camera[ob.camera].push_back(&*v);
    pv.by_frame[ob.frame].push_back(&*v);
  }
  for (int c = 0; c < nc; ++c)
    MUGEN_CHECK(!pv.by_camera[c].empty(), "camera " + intrinsics[c].name,
                "never sees the board in any of the " << frame_count
                                                      << " frame sets: it cannot be calibrated "
                                                         "(aim it at the capture volume, or move "
                                                         "the board where it looks)");
  MUGEN_CHECK(pv.by_frame.count(o.floor_frame), "frame set " + std::to_string(o.floor_frame) + " (floor)",
              "no camera sees the board lying on the floor, which fixes the world frame");
  return pv;
}

// Step 2: which cameras saw the board together.
SharedFrames sharedFrames(const PosedViews& pv, int nc) {
  SharedFrames shared(nc, std::vector<std::vector<uint32_t>>(nc));
  for (const auto& [f, views] : pv.by_frame)
    for (const PnpView* a : views)
      for (const PnpView* b : views)
        if (a->camera != b->camera) shared[a->camera][b->camera].push_back(f);
  return shared;
}

// Step 3: camera poses along a maximum spanning tree (Prim) grown from the reference camera,
// the one that saw the floor pose largest.
std::vector<Eigen::Isometry3d> initializeCameras(const std::vector<Camera>& intrinsics,
                                                 const BoardSpec& board, const PosedViews& pv,
                                                 const SharedFrames& shared, uint32_t floor_frame,
                                                 ExtrinsicsResult& res) {
  const int nc = static_cast<int>(intrinsics.size());
  std::vector<std::optional<Eigen::Isometry3d>> cam_from_world(nc);
  int ref = -1;
  for (const PnpView* v : pv.by_frame.at(floor_frame))
    if (ref < 0 || v->area_px > pv.find(ref, floor_frame)->area_px) ref = v->camera;
  cam_from_world[ref] =
      pv.find(ref, floor_frame)->cam_from_board * board.worldFromFloorBoard().inverse();
  res.reference_camera = intrinsics[ref].name;
  res.cameras[ref].initialized_from = "floor";
  for (;;) {
    int best_a = -1, best_c = -1;
    size_t best_n = 0;
    for (int a = 0; a < nc; ++a) {
      if (!cam_from_world[a]) continue;
      for (int c = 0; c < nc; ++c)
        if (!cam_from_world[c] && shared[a][c].size() > best_n) {
          best_n = shared[a][c].size();
          best_a = a;
          best_c = c;
        }
    }
    if (best_c < 0) break;
    std::vector<Eigen::Isometry3d> estimates;
    for (uint32_t f : shared[best_a][best_c])
      estimates.push_back(pv.find(best_c, f)->cam_from_board *
                          pv.find(best_a, f)->cam_from_board.inverse() * *cam_from_world[best_a]);
    cam_from_world[best_c] = meanPose(estimates);
    res.cameras[best_c].initialized_from = intrinsics[best_a].name;
    res.cameras[best_c].tree_shared_views = static_cast<int>(best_n);
  }
  std::vector<Eigen::Isometry3d> out;
  for (int c = 0; c < nc; ++c) {
    if (!cam_from_world[c]) {
      std::ostringstream os;
      os << "sees the board in " << pv.by_camera[c].size()
         << " frame sets, but never together with a camera connected to the reference camera "
         << intrinsics[ref].name << ", so its pose relative to the rig is unknown";
      throw Error("camera " + intrinsics[c].name, os.str());
    }
    out.push_back(*cam_from_world[c]);
  }
  return out;
}

// The adjustment's problem over the posed views, with the index of each frame set's board pose.
struct RigProblem {
  BundleProblem prob;
  std::map<uint32_t, int> board_of_frame;

  // The observations of every posed view but those in `drop`.
  void setObservations(const PosedViews& pv, const std::set<const PnpView*>& drop) {
    prob.observations.clear();
    for (const auto& [f, views] : pv.by_frame)
      for (const PnpView* v : views)
        if (!drop.count(v)) prob.observations.push_back({v->camera, board_of_frame.at(f), v->obs->corners});
  }

  ViewError errorOf(const PnpView& v, const BoardSpec& board) const {
    return viewError(prob.cameras[v.camera], prob.world_from_board[board_of_frame.at(v.frame)],
                     board, *v.obs);
  }

  double rms() const {
    size_t n = 0;
    double sum = 0;
    for (const auto& ob : prob.observations)
      for (size_t k = 0; k < ob.pixels.size(); ++k) {
        sum += (prob.cameras[ob.camera].project(prob.world_from_board[ob.board] * prob.board_points[k]) -
                ob.pixels[k]).squaredNorm();
        ++n;
      }
    return std::sqrt(sum / std::max<size_t>(n, 1));
  }
};

// Step 4: board poses from the cameras that saw them; the floor pose is the world and fixed.
RigProblem initialProblem(const std::vector<Camera>& intrinsics, const BoardSpec& board,
                          const PosedViews& pv, const std::vector<Eigen::Isometry3d>& cam_from_world,
                          uint32_t floor_frame) {
  RigProblem rp;
  BundleProblem& prob = rp.prob;
  prob.cameras = intrinsics;
  for (size_t c = 0; c < intrinsics.size(); ++c) prob.cameras[c].cam_from_world = cam_from_world[c];
  prob.board_points = board.objectPoints();
  for (const auto& [f, views] : pv.by_frame) {
    std::vector<Eigen::Isometry3d> est;
    for (const PnpView* v : views) est.push_back(cam_from_world[v->camera].inverse() * v->cam_from_board);
    rp.board_of_frame[f] = static_cast<int>(prob.world_from_board.size());
    prob.world_from_board.push_back(f == floor_frame ? board.worldFromFloorBoard() : meanPose(est));
    prob.board_fixed.push_back(f == floor_frame);
  }
  rp.setObservations(pv, {});
  return rp;
}

// Step 5: the joint adjustment; one round of dropping the views that do not fit, then again.
// Returns the dropped views.
std::set<const PnpView*> adjust(RigProblem& rp, const PosedViews& pv, const BoardSpec& board,
                                const std::vector<Camera>& intrinsics, const ExtrinsicsOptions& o,
                                ExtrinsicsResult& res) {
  BundleOptions bo;
  bo.refine = o.refine;
  res.bundle = bundleAdjust(rp.prob, bo);
  std::vector<std::pair<double, const PnpView*>> errs;
  for (const auto& [f, views] : pv.by_frame)
    for (const PnpView* v : views) {
      const ViewError e = rp.errorOf(*v, board);
      errs.push_back({std::sqrt(e.sum_sq / e.n), v});
    }
  std::vector<double> sorted;
  for (const auto& e : errs) sorted.push_back(e.first);
  std::sort(sorted.begin(), sorted.end());
  const double limit = std::max(1.0, o.outlier_factor * sorted[sorted.size() / 2]);
  std::set<const PnpView*> dropped;
  for (const auto& [e, v] : errs)
    if (e > limit && v->frame != o.floor_frame) {
      dropped.insert(v);
      spdlog::warn("camera {}: frame set {}: view dropped as an outlier ({:.2f} px RMS)",
                   intrinsics[v->camera].name, v->frame, e);
    }
  if (dropped.empty()) return dropped;
  BundleProblem& prob = rp.prob;
  rp.setObservations(pv, dropped);
  // Boards left with no view stay at their value but must not enter the problem.
  std::vector<int> seen(prob.world_from_board.size(), 0);
  for (const auto& ob : prob.observations) ++seen[ob.board];
  for (size_t b = 0; b < seen.size(); ++b)
    if (!seen[b]) prob.board_fixed[b] = true;
  for (size_t c = 0; c < intrinsics.size(); ++c) {
    bool any = false;
    for (const auto& ob : prob.observations) any |= ob.camera == static_cast<int>(c);
    MUGEN_CHECK(any, "camera " + intrinsics[c].name,
                "every view of the board was an outlier: check this camera's intrinsics");
  }
  const BundleResult again = bundleAdjust(prob, bo);
  res.bundle.iterations += again.iterations;
  res.bundle.final_rms_px = again.final_rms_px;
  res.bundle.converged = again.converged;
  return dropped;
}

// Step 6: the rig, the board poses used, and the quality figures.
void summarize(const RigProblem& rp, const PosedViews& pv, const std::set<const PnpView*>& dropped,
               const BoardSpec& board, const std::vector<Camera>& intrinsics,
               const ExtrinsicsOptions& o, ExtrinsicsResult& res) {
  const int nc = static_cast<int>(intrinsics.size());
  std::vector<ViewError> per_cam(nc);
  std::set<uint32_t> used_frames;
  res.shared_views.assign(nc, std::vector<int>(nc, 0));
  std::map<uint32_t, std::vector<int>> cams_in_frame;
  double total_sq = 0;
  size_t total_n = 0;
  for (const auto& [f, views] : pv.by_frame)
    for (const PnpView* v : views) {
      if (dropped.count(v)) {
        ++res.cameras[v->camera].rejected;
        continue;
      }
      const ViewError e = rp.errorOf(*v, board);
      ViewError& pc = per_cam[v->camera];
      pc.sum_sq += e.sum_sq;
      pc.n += e.n;
      pc.max = std::max(pc.max, e.max);
      total_sq += e.sum_sq;
      total_n += e.n;
      ++res.cameras[v->camera].views;
      used_frames.insert(f);
      cams_in_frame[f].push_back(v->camera);
    }
  for (const auto& [f, cams] : cams_in_frame)
    for (int a : cams)
      for (int b : cams)
        if (a != b) ++res.shared_views[a][b];
  res.frames_used = static_cast<uint32_t>(used_frames.size());
  res.rms_px = std::sqrt(total_sq / std::max<size_t>(total_n, 1));
  for (const auto& [f, b] : rp.board_of_frame)
    if (used_frames.count(f)) res.world_from_board[f] = rp.prob.world_from_board[b];
  res.rig.cameras = rp.prob.cameras;
  res.rig.capture_volume = o.capture_volume;
  for (int c = 0; c < nc; ++c) {
    CameraQuality& q = res.cameras[c];
    q.rms_px = per_cam[c].n ? std::sqrt(per_cam[c].sum_sq / per_cam[c].n) : 0;
    q.max_px = per_cam[c].max;
    for (int d = 0; d < nc; ++d)
      if (res.shared_views[c][d] > 0) q.shares_with.push_back(intrinsics[d].name);
    if (res.rig.capture_volume) q.volume_coverage = volumeCoverage(res.rig.cameras[c], *res.rig.capture_volume);
  }
}

}  // namespace

ExtrinsicsResult solveExtrinsics(const std::vector<Camera>& intrinsics, const BoardSpec& board,
                                 const std::vector<RigObservation>& observations,
                                 uint32_t frame_count, const ExtrinsicsOptions& o) {
  board.validate("extrinsics: board");
  const int nc = static_cast<int>(intrinsics.size());
  MUGEN_CHECK(nc > 0, "extrinsics", "no cameras");
  MUGEN_CHECK(o.floor_frame < frame_count, "extrinsics --floor-frame",
              "floor frame set " << o.floor_frame << " is not in the take's " << frame_count
                                 << " frame sets");
  ExtrinsicsResult res;
  res.frames = frame_count;
  res.cameras.resize(nc);
  for (int c = 0; c < nc; ++c) res.cameras[c].name = intrinsics[c].name;

  const PosedViews pv = poseViews(intrinsics, board, observations, frame_count, o, res);
  const SharedFrames shared = sharedFrames(pv, nc);
  const std::vector<Eigen::Isometry3d> cam_from_world =
      initializeCameras(intrinsics, board, pv, shared, o.floor_frame, res);
  RigProblem rp = initialProblem(intrinsics, board, pv, cam_from_world, o.floor_frame);
  res.initial_rms_px = rp.rms();
  const std::set<const PnpView*> dropped = adjust(rp, pv, board, intrinsics, o, res);
  summarize(rp, pv, dropped, board, intrinsics, o, res);
  return res;
}

std::vector<Camera> loadIntrinsics(const std::string& dir, const Rig& take_rig) {
  std::vector<Camera> out;
  for (const Camera& tc : take_rig.cameras) {
    const std::string path = (fs::path(dir) / (tc.name + ".json")).string();
    std::error_code ec;
    MUGEN_CHECK(fs::is_regular_file(path, ec), "camera " + tc.name,
                "no intrinsics: " << path
                                  << " is missing (write it with `mugen-capture calibrate "
                                     "intrinsics --out "
                                  << path << "`)");
    const Rig r = Rig::load(path);
    const Camera* c = r.find(tc.name);
    if (!c && r.cameras.size() == 1) c = &r.cameras[0];
    MUGEN_CHECK(c, "camera " + tc.name, path << " holds no camera named " << tc.name);
    MUGEN_CHECK(c->width == tc.width && c->height == tc.height, "camera " + tc.name,
                path << " was calibrated at " << c->width << "x" << c->height
                     << ", the take's images are " << tc.width << "x" << tc.height);
    Camera cam = *c;
    cam.name = tc.name;
    cam.serial = tc.serial;
    cam.cam_from_world = Eigen::Isometry3d::Identity();
    out.push_back(cam);
  }
  return out;
}

ExtrinsicsResult calibrateExtrinsics(const std::string& take_dir, const BoardSpec& board,
                                     const std::vector<Camera>& intrinsics,
                                     const ExtrinsicsOptions& options) {
  board.validate("board " + board.text());
  const TakeReader take(take_dir);
  const size_t nc = take.cameraCount();
  MUGEN_CHECK(intrinsics.size() == nc, take_dir,
              intrinsics.size() << " cameras' intrinsics for the take's " << nc << " cameras");
  for (size_t c = 0; c < nc; ++c)
    MUGEN_CHECK(intrinsics[c].name == take.info().cameras[c].name, take_dir,
                "intrinsics " << c << " are for " << intrinsics[c].name << ", the take's camera "
                              << c << " is " << take.info().cameras[c].name);
  const uint32_t frames = take.frameCount();
  MUGEN_CHECK(frames > 0, take_dir, "the take has no frame sets");
  std::vector<Detection> det(static_cast<size_t>(frames) * nc);
  {
    std::optional<Progress> progress;
    if (options.progress) progress.emplace("detect board", det.size());
    tbb::parallel_for(size_t{0}, det.size(), [&](size_t i) {
      const uint32_t f = static_cast<uint32_t>(i / nc);
      const size_t c = i % nc;
      const std::optional<Image> img = take.readImage(f, c);
      if (img) det[i] = detectBoard(*img, board, options.detect);
      if (progress) progress->tick();
    });
  }
  std::vector<RigObservation> obs;
  std::vector<std::map<DetectStatus, int>> counts(nc);
  for (size_t i = 0; i < det.size(); ++i) {
    const size_t c = i % nc;
    ++counts[c][det[i].status];
    if (det[i].ok())
      obs.push_back({static_cast<int>(c), static_cast<uint32_t>(i / nc), det[i].corners});
  }
  for (size_t c = 0; c < nc; ++c) {
    if (counts[c][DetectStatus::kFound] > 0) continue;
    std::ostringstream os;
    os << "never sees the " << board.cols << "x" << board.rows << " board in any of the " << frames
       << " frame sets of " << take_dir;
    std::string sep = " (";
    for (const auto& [s, n] : counts[c]) {
      if (s == DetectStatus::kNoBoard) continue;
      os << sep << n << " " << detectStatusName(s);
      sep = ", ";
    }
    if (sep != " (") os << ")";
    if (counts[c][DetectStatus::kLargerBoard] > 0)
      os << "; the board shows more squares than the spec " << board.text() << " says";
    os << ": it cannot be calibrated";
    throw Error("camera " + intrinsics[c].name, os.str());
  }
  ExtrinsicsOptions o = options;
  if (!o.capture_volume) o.capture_volume = take.rig().capture_volume;
  ExtrinsicsResult r = solveExtrinsics(intrinsics, board, obs, frames, o);
  for (size_t c = 0; c < nc; ++c)
    for (const auto& [s, n] : counts[c])
      if (s != DetectStatus::kFound && s != DetectStatus::kNoBoard) r.cameras[c].rejected += n;
  r.rig.name = take.rig().name.empty() ? "calibrated" : take.rig().name;
  return r;
}

nlohmann::json toJson(const ExtrinsicsResult& r) {
  nlohmann::json cams = nlohmann::json::array();
  for (size_t i = 0; i < r.cameras.size(); ++i) {
    const CameraQuality& q = r.cameras[i];
    const Camera& c = r.rig.cameras[i];
    const Eigen::Vector3d centre = c.center();
    cams.push_back({{"name", q.name},
                    {"views", q.views},
                    {"rejected", q.rejected},
                    {"rms_px", q.rms_px},
                    {"max_px", q.max_px},
                    {"initialized_from", q.initialized_from},
                    {"tree_shared_views", q.tree_shared_views},
                    {"shares_views_with", q.shares_with},
                    {"volume_coverage", q.volume_coverage},
                    {"centre_m", {centre.x(), centre.y(), centre.z()}},
                    {"fx", c.fx},
                    {"fy", c.fy},
                    {"cx", c.cx},
                    {"cy", c.cy}});
  }
  return {{"reference_camera", r.reference_camera},
          {"frames", r.frames},
          {"frames_used", r.frames_used},
          {"initial_rms_px", r.initial_rms_px},
          {"rms_px", r.rms_px},
          {"bundle",
           {{"iterations", r.bundle.iterations},
            {"initial_rms_px", r.bundle.initial_rms_px},
            {"final_rms_px", r.bundle.final_rms_px},
            {"converged", r.bundle.converged}}},
          {"shared_views", r.shared_views},
          {"cameras", cams}};
}

}  // namespace mugen::calib
