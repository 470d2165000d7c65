#include "capture/studio/calib_record.h"

#include <spdlog/spdlog.h>

#include <cmath>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <random>

#include "capture/studio/board_render.h"
#include "capture/studio/renderer.h"
#include "capture/studio/sim_record.h"
#include "core/error.h"
#include "core/fileio.h"
#include "core/progress.h"
#include "core/report.h"
#include "core/take.h"

namespace mugen::studio {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

json poseJson(const Eigen::Isometry3d& t) {
  json rot = json::array();
  for (int i = 0; i < 3; ++i) rot.push_back({t.linear()(i, 0), t.linear()(i, 1), t.linear()(i, 2)});
  return {{"rotation", rot},
          {"translation", {t.translation().x(), t.translation().y(), t.translation().z()}}};
}

Eigen::Isometry3d poseFromJson(const json& j, const std::string& where) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  try {
    for (int i = 0; i < 3; ++i) {
      for (int k = 0; k < 3; ++k) t.linear()(i, k) = j.at("rotation").at(i).at(k).get<double>();
      t.translation()(i) = j.at("translation").at(i).get<double>();
    }
  } catch (const json::exception& e) {
    throw Error(where, std::string("pose: ") + e.what());
  }
  return t;
}

void writePng(const std::string& path, const Image& rgb) {
  const cv::Mat m(rgb.height, rgb.width, CV_8UC3, const_cast<uint8_t*>(rgb.data.data()));
  cv::Mat bgr;
  cv::cvtColor(m, bgr, cv::COLOR_RGB2BGR);
  std::vector<uint8_t> png;
  MUGEN_CHECK(cv::imencode(".png", bgr, png, {cv::IMWRITE_PNG_COMPRESSION, 1}), path,
              "PNG encoding failed");
  writeFileAtomic(path, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
}

Image greyImage(int w, int h) {
  Image img;
  img.width = w;
  img.height = h;
  img.format = PixelFormat::kRgb8;
  img.data.assign(img.expectedSize(), 118);
  return img;
}

Eigen::Vector3d boardCentre(const calib::BoardSpec& b) {
  return {(b.cols - 1) * b.square_m / 2, (b.rows - 1) * b.square_m / 2, 0};
}

// A board pose whose printed face looks along `front` (towards the cameras), turned by `roll`
// about its normal, centred at `centre`.
Eigen::Isometry3d boardFacing(const calib::BoardSpec& b, const Eigen::Vector3d& centre,
                              const Eigen::Vector3d& front, double roll) {
  const Eigen::Vector3d z = -front.normalized();
  Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ());
  if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitX();
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d r;
  r << x, y, z;
  r = r * Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = r;
  t.translation() = centre - r * boardCentre(b);
  return t;
}

uint64_t mixSeed(uint32_t seed, uint64_t a, uint64_t b) {
  uint64_t h = 0x9e3779b97f4a7c15ull ^ seed;
  h ^= a + 0x632be59bd9b4e019ull + (h << 6) + (h >> 2);
  h ^= b + 0x85ebca6b0b4d1c2full + (h << 6) + (h >> 2);
  return h;
}

}  // namespace

bool boardFullyVisible(const Camera& cam, const calib::BoardSpec& board,
                       const Eigen::Isometry3d& world_from_board, double margin_px) {
  const Eigen::Isometry3d cam_from_board = cam.cam_from_world * world_from_board;
  // Printed face towards the camera: the camera centre at negative board z.
  const Eigen::Vector3d eye = cam_from_board.inverse().translation();
  if (eye.z() >= 0) return false;
  const Eigen::Vector3d centre = cam_from_board * boardCentre(board);
  const double cosv = std::abs(cam_from_board.linear().col(2).dot(centre.normalized()));
  if (cosv < 0.3) return false;  // seen within ~73 degrees of face-on
  // The squares and half the white margin: detectors need some quiet zone around the pattern.
  Eigen::AlignedBox2d sq = board.squaresExtent();
  const Eigen::Vector2d quiet = Eigen::Vector2d::Constant(0.5 * board.margin_m);
  sq = Eigen::AlignedBox2d(sq.min() - quiet, sq.max() + quiet);
  const int n = 16;
  for (int k = 0; k <= n; ++k) {
    const double a = static_cast<double>(k) / n;
    const Eigen::Vector2d lo = sq.min(), hi = sq.max();
    const Eigen::Vector2d e[4] = {{lo.x() + a * (hi.x() - lo.x()), lo.y()},
                                  {lo.x() + a * (hi.x() - lo.x()), hi.y()},
                                  {lo.x(), lo.y() + a * (hi.y() - lo.y())},
                                  {hi.x(), lo.y() + a * (hi.y() - lo.y())}};
    for (const auto& q : e) {
      Eigen::Vector2d px;
      if (!cam.project(world_from_board * Eigen::Vector3d(q.x(), q.y(), 0), &px)) return false;
      if (!(px.x() >= margin_px && px.y() >= margin_px && px.x() <= cam.width - 1 - margin_px &&
            px.y() <= cam.height - 1 - margin_px))
        return false;
    }
  }
  // Squares big enough to find: 10 px between neighbouring corners.
  Eigen::Vector2d p0, p1, p2;
  cam.project(world_from_board * board.corner(0), &p0);
  cam.project(world_from_board * board.corner(1), &p1);
  cam.project(world_from_board * board.corner(board.cols), &p2);
  return (p1 - p0).norm() > 10 && (p2 - p0).norm() > 10;
}

std::vector<Eigen::Isometry3d> readGroundTruthBoardPoses(const std::string& take_dir) {
  const std::string path = (fs::path(take_dir) / "ground_truth" / "board_poses.json").string();
  const json j = readJsonFile(path);
  std::vector<Eigen::Isometry3d> out;
  MUGEN_CHECK(j.contains("frames") && j["frames"].is_array(), path, "no frames array");
  for (const json& f : j["frames"]) out.push_back(poseFromJson(f.at("world_from_board"), path));
  return out;
}

std::vector<Eigen::Isometry3d> calibrationPoses(const Rig& rig, const calib::BoardSpec& board,
                                               uint32_t count, uint32_t seed, int min_cameras,
                                               const std::string& where) {
  // The poses: the floor pose, then poses around the volume facing every way in turn.
  std::vector<Eigen::Isometry3d> poses = {board.worldFromFloorBoard()};
  Eigen::AlignedBox3d vol = rig.capture_volume.value_or(
      Eigen::AlignedBox3d(Eigen::Vector3d(-0.5, -0.5, 0), Eigen::Vector3d(0.5, 0.5, 1.8)));
  const Eigen::Vector3d lo(vol.min().x() + 0.15, vol.min().y() + 0.15,
                           std::max(vol.min().z(), 0.0) + 0.45);
  const Eigen::Vector3d hi(vol.max().x() - 0.15, vol.max().y() - 0.15,
                           std::max(lo.z() + 0.1, vol.max().z() - 0.3));
  std::mt19937_64 rng(mixSeed(seed, 1, 0));
  std::uniform_real_distribution<double> u01(0, 1);
  for (uint32_t k = 0; k < count; ++k) {
    std::optional<Eigen::Isometry3d> best;
    int best_seen = 0;
    for (int attempt = 0; attempt < 400 && best_seen < min_cameras + 1; ++attempt) {
      const Eigen::Vector3d c = lo + Eigen::Vector3d(u01(rng), u01(rng), u01(rng)).cwiseProduct(hi - lo);
      const double yaw = 2 * M_PI * (k + 0.5 * u01(rng)) / count;
      const double el = (5 + 35 * u01(rng)) * M_PI / 180;
      const double roll = (u01(rng) - 0.5) * 60 * M_PI / 180;
      const Eigen::Vector3d front(std::cos(el) * std::cos(yaw), std::cos(el) * std::sin(yaw),
                                  std::sin(el));
      const Eigen::Isometry3d p = boardFacing(board, c, front, roll);
      int seen = 0;
      for (const Camera& cam : rig.cameras) seen += boardFullyVisible(cam, board, p, 6) ? 1 : 0;
      if (seen > best_seen) {
        best_seen = seen;
        best = p;
      }
    }
    MUGEN_CHECK(best_seen >= 1, where,
                "no camera of the rig sees the whole board " << board.text()
                                                             << " anywhere in the capture volume");
    if (best_seen < min_cameras)
      spdlog::warn("calibration pose {}: only {} camera(s) see the whole board", k + 1, best_seen);
    poses.push_back(*best);
  }

  return poses;
}

json toJson(const CalibrationRecordResult& r) {
  return {{"frame_sets", r.frame_sets},
          {"cameras", r.cameras},
          {"views_per_camera", r.views_per_camera},
          {"intrinsics_images", r.intrinsics_images},
          {"seconds", r.seconds}};
}

namespace {

// What both recordings draw through: the rig, each camera's background and board renderer.
struct Studio {
  Rig rig;
  std::vector<Image> backgrounds;
  std::vector<std::unique_ptr<BoardRenderer>> boards;
};

Studio openStudio(const CalibrationRecordOptions& o) {
  Studio s;
  s.rig = Rig::load(o.rig_path);
  MUGEN_CHECK(!s.rig.cameras.empty(), o.rig_path, "the rig has no cameras");
  std::unique_ptr<StudioRenderer> renderer;
  if (o.room) renderer = std::make_unique<StudioRenderer>(s.rig, RenderOptions{.samples = 4, .seed = o.seed});
  for (size_t c = 0; c < s.rig.cameras.size(); ++c)
    s.backgrounds.push_back(renderer ? renderer->renderBackground(c)
                                     : greyImage(s.rig.cameras[c].width, s.rig.cameras[c].height));
  renderer.reset();
  for (const Camera& c : s.rig.cameras) s.boards.push_back(std::make_unique<BoardRenderer>(c));
  return s;
}

// The calibration take and its ground_truth/board_poses.json.
void recordTake(const CalibrationRecordOptions& o, const Studio& s, CalibrationRecordResult& res) {
  const Rig& rig = s.rig;
  const size_t nc = rig.cameras.size();
  const std::vector<Eigen::Isometry3d> poses =
      calibrationPoses(rig, o.board, o.poses, o.seed, o.min_cameras, o.rig_path);
  const TakeInfo info = simTakeInfo(rig, 1);
  TakeWriter writer(o.take_dir, rig, info, {.encoding = defaultFrameEncoding()});
  try {
    const fs::path gt = fs::path(o.take_dir) / "ground_truth";
    fs::create_directories(gt);
    for (size_t c = 0; c < nc; ++c) writer.writeBackground(c, s.backgrounds[c]);
    json frames = json::array();
    std::optional<Progress> progress;
    if (o.progress) progress.emplace("record calibration take", poses.size());
    for (uint32_t f = 0; f < poses.size(); ++f) {
      std::vector<std::optional<Image>> images(nc);
      json seen = json::array();
      for (size_t c = 0; c < nc; ++c) {
        Image img = s.backgrounds[c];
        s.boards[c]->draw(o.board, poses[f], img, o.supersample);
        addSensorNoise(img, o.noise_sigma, mixSeed(o.seed, f + 1, c + 1));
        images[c] = std::move(img);
        if (boardFullyVisible(rig.cameras[c], o.board, poses[f])) {
          ++res.views_per_camera[c];
          seen.push_back(rig.cameras[c].name);
        }
      }
      writer.writeSet(f, f / info.fps, images);
      frames.push_back({{"frame", f},
                        {"floor", f == 0},
                        {"world_from_board", poseJson(poses[f])},
                        {"fully_visible_in", seen}});
      if (progress) progress->tick();
    }
    if (progress) progress->finish();
    writeJsonAtomic((gt / "board_poses.json").string(),
                    {{"format", "mugen.ground_truth.board_poses"},
                     {"version", 1},
                     {"board", o.board.toJson()},
                     {"board_spec", o.board.text()},
                     {"floor_frame", 0},
                     {"units", "metres, world frame (+Z up)"},
                     {"frames", frames}});
    rig.save((gt / "rig.json").string());
    writer.finish("complete");
  } catch (const std::exception& e) {
    try {
      writer.finish("aborted", e.what());
    } catch (...) {
    }
    throw;
  }
  res.frame_sets = static_cast<uint32_t>(poses.size());
}

// A board pose (camera frame) for intrinsics view `v`: aimed at a cell of a 3x3 grid over the
// image, the corners first (distortion is largest there), large enough that its corners reach
// towards the image borders.
Eigen::Isometry3d intrinsicsViewPose(const Camera& cam, const calib::BoardSpec& board, uint32_t v,
                                     std::mt19937_64& rng) {
  static constexpr int kCellOrder[9] = {0, 8, 2, 6, 4, 1, 7, 3, 5};
  const int cell = kCellOrder[v % 9];
  const double gx[3] = {0.2, 0.5, 0.8};
  const Eigen::AlignedBox2d ext = board.extent();
  std::uniform_real_distribution<double> u01(0, 1);
  for (int attempt = 0; attempt < 2000; ++attempt) {
    const double fu = gx[cell % 3] + (u01(rng) - 0.5) * 0.15;
    const double fv = gx[cell / 3] + (u01(rng) - 0.5) * 0.15;
    const double fill = 0.45 + 0.4 * u01(rng);  // of the image width
    const double dist = ext.sizes().x() * cam.fx / (fill * cam.width);
    const Eigen::Vector2d n =
        cam.undistort({(fu * cam.width - cam.cx) / cam.fx, (fv * cam.height - cam.cy) / cam.fy});
    const Eigen::Vector3d centre = Eigen::Vector3d(n.x(), n.y(), 1).normalized() * dist;
    const double tilt = 45 * M_PI / 180;
    const Eigen::Matrix3d r =
        (Eigen::AngleAxisd((u01(rng) - 0.5) * 2 * tilt, Eigen::Vector3d::UnitX()) *
         Eigen::AngleAxisd((u01(rng) - 0.5) * 2 * tilt, Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd((u01(rng) - 0.5) * 0.6, Eigen::Vector3d::UnitZ()))
            .toRotationMatrix();
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.linear() = r;
    t.translation() = centre - r * boardCentre(board);
    if (boardFullyVisible(cam, board, cam.world_from_cam() * t, 4)) return t;
  }
  throw Error("camera " + cam.name, "found no board pose filling the picture (image " +
                                        std::to_string(cam.width) + "x" +
                                        std::to_string(cam.height) + ")");
}

// Per camera, views of the board filling much of the picture, with their truth.
void recordIntrinsicsViews(const CalibrationRecordOptions& o, const Studio& s,
                           CalibrationRecordResult& res) {
  const Rig& rig = s.rig;
  const size_t nc = rig.cameras.size();
  const fs::path root(o.intrinsics_dir);
  fs::create_directories(root / "ground_truth");
  std::vector<size_t> which;
  if (o.cameras.empty())
    for (size_t c = 0; c < nc; ++c) which.push_back(c);
  for (const std::string& name : o.cameras) {
    size_t c = 0;
    while (c < nc && rig.cameras[c].name != name) ++c;
    MUGEN_CHECK(c < nc, o.rig_path, "no camera named " << name);
    which.push_back(c);
  }
  std::optional<Progress> progress;
  if (o.progress) progress.emplace("record intrinsics views", which.size() * o.views);
  for (size_t c : which) {
    const Camera& cam = rig.cameras[c];
    fs::create_directories(root / cam.name);
    std::mt19937_64 rng(mixSeed(o.seed, 2, c));
    json views = json::array();
    for (uint32_t v = 0; v < o.views; ++v) {
      const Eigen::Isometry3d cam_from_board = intrinsicsViewPose(cam, o.board, v, rng);
      const Eigen::Isometry3d world_from_board = cam.world_from_cam() * cam_from_board;
      Image img = s.backgrounds[c];
      s.boards[c]->draw(o.board, world_from_board, img, o.supersample);
      addSensorNoise(img, o.noise_sigma, mixSeed(o.seed, 1000 + v, c + 1));
      char name[32];
      std::snprintf(name, sizeof name, "view_%03u.png", v);
      writePng((root / cam.name / name).string(), img);
      views.push_back({{"image", name}, {"cam_from_board", poseJson(cam_from_board)}});
      ++res.intrinsics_images;
      if (progress) progress->tick();
    }
    Rig one;
    one.name = cam.name;
    one.cameras = {cam};
    one.save((root / "ground_truth" / (cam.name + ".json")).string());
    writeJsonAtomic((root / "ground_truth" / (cam.name + ".views.json")).string(),
                    {{"format", "mugen.ground_truth.intrinsics_views"},
                     {"version", 1},
                     {"camera", cam.name},
                     {"board_spec", o.board.text()},
                     {"views", views}});
  }
}

}  // namespace

CalibrationRecordResult recordCalibration(const CalibrationRecordOptions& o) {
  Stopwatch clock;
  o.board.validate("board " + o.board.text());
  MUGEN_CHECK(!o.rig_path.empty(), "record-calibration --rig", "needs the rig to film through");
  MUGEN_CHECK(!o.take_dir.empty() || !o.intrinsics_dir.empty(), "record-calibration",
              "nothing to record: give --out (a take) and/or --intrinsics-images");
  MUGEN_CHECK(o.supersample >= 1 && o.supersample <= 32, "record-calibration --supersample",
              o.supersample << " not in 1..32");
  const Studio studio = openStudio(o);
  CalibrationRecordResult res;
  res.cameras = studio.rig.cameras.size();
  res.views_per_camera.assign(res.cameras, 0);
  if (!o.take_dir.empty()) recordTake(o, studio, res);
  if (!o.intrinsics_dir.empty()) recordIntrinsicsViews(o, studio, res);
  res.seconds = clock.seconds();
  return res;
}

}  // namespace mugen::studio
