// The virtual studio under real-camera conditions, out through foreign files and back: the
// built-in walk and wave recorded through the small 4-camera rig config/rig-small4.json with
// lossy video, sensor noise, lens blur and exposure drift; exported as one lossless video per
// camera (FFV1: the record's H.264 is the lossy step, as a real camera's file), PNG plates and
// OpenCV YAML calibrations in millimetres with world z down; imported twice (segmented from the
// plates, and with the studio's true masks) and reconstructed with no config. Prints and
// reports the figures docs/reconstruction.md ("Real-camera conditions") gives: the derived
// capture volume against the true vertices, the share of near-vertical normals, the normal
// error, truth-to-reconstruction over the seen surface, and the surface stage's time against
// the same frames through the 8-camera studio rig.
//
//   real_camera_bench [--work DIR] [--frames 6] [--voxel 0.01] [--report FILE]
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <unistd.h>

#include <unordered_map>

#include "capture/import/import.h"
#include "capture/studio/sim_record.h"
#include "core/cli.h"
#include "core/clip.h"
#include "core/error.h"
#include "core/report.h"
#include "core/rig.h"
#include "core/take.h"
#include "preprocess/reconstruct/colour.h"
#include "preprocess/reconstruct/pipeline.h"
#include "tests/preprocess/reconstruct/surface_distance.h"

namespace {

using namespace mugen;
namespace fs = std::filesystem;

// The project's config/ folder, beside this file's tests/bench/.
std::string configDir() {
  return (fs::path(__FILE__).parent_path().parent_path().parent_path() / "config").string();
}

cv::Mat bgrOf(const Image& rgb_image) {
  const Image img = rgb_image.format == PixelFormat::kRgb8 ? rgb_image : toRgb8(rgb_image);
  const cv::Mat rgb(img.height, img.width, CV_8UC3, const_cast<uint8_t*>(img.data.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  return bgr;
}

// The take as another system hands it over; returns the import options (no masks yet).
importer::ImportOptions exportTake(const std::string& take_dir, const fs::path& out, double fps) {
  const TakeReader take(take_dir);
  const Rig file_rig = transformRig(take.rig(), zUpFromUp(-Eigen::Vector3d::UnitZ()).inverse());
  fs::create_directories(out);
  importer::ImportOptions imp;
  for (size_t c = 0; c < take.cameraCount(); ++c) {
    const std::string name = take.info().cameras[c].name;
    const std::string video = (out / (name + ".mkv")).string();
    const Camera& cam = file_rig.cameras[c];
    cv::VideoWriter w(video, cv::CAP_FFMPEG, cv::VideoWriter::fourcc('F', 'F', 'V', '1'), fps,
                      cv::Size(cam.width, cam.height), true);
    MUGEN_CHECK(w.isOpened(), video, "cannot write FFV1");
    for (uint32_t f = 0; f < take.frameCount(); ++f) w.write(bgrOf(*take.readImage(f, c)));
    w.release();
    const std::string bg = (out / (name + "_bg.png")).string();
    MUGEN_CHECK(cv::imwrite(bg, bgrOf(*take.background(c))), bg, "cannot write");
    const std::string yml = (out / (name + ".yml")).string();
    exportOpenCvCamera(cam, yml, 0.001);
    imp.cameras.push_back({name, video, bg, yml, "", ""});
  }
  imp.metres_per_unit = 0.001;
  imp.world_up = "-z";
  imp.progress = false;
  return imp;
}

nlohmann::json reconstruct(const std::string& take, const std::string& clip, double voxel) {
  reconstruct::ReconstructOptions o;
  o.take_dir = take;
  o.out_path = clip;
  o.voxel_size = voxel;
  o.progress = false;
  return reconstruct::reconstructTake(o, reconstruct::ReconstructConfig{});  // no config file
}

// Vertices bucketed in cells of `cell` metres: the nearest within `radius` <= cell.
class VertexGrid {
 public:
  VertexGrid(const Mesh& m, double cell) : m_(m), cell_(cell) {
    for (size_t i = 0; i < m.positions.size(); ++i) cells_[key(m.positions[i].cast<double>())].push_back(i);
  }
  long nearest(const Eigen::Vector3d& p, double radius) const {
    const Eigen::Vector3i k = cellOf(p);
    long best = -1;
    double bd = radius * radius;
    for (int z = -1; z <= 1; ++z)
      for (int y = -1; y <= 1; ++y)
        for (int x = -1; x <= 1; ++x) {
          auto it = cells_.find(hash(k + Eigen::Vector3i(x, y, z)));
          if (it == cells_.end()) continue;
          for (size_t i : it->second) {
            const double d = (m_.positions[i].cast<double>() - p).squaredNorm();
            if (d <= bd) bd = d, best = static_cast<long>(i);
          }
        }
    return best;
  }

 private:
  Eigen::Vector3i cellOf(const Eigen::Vector3d& p) const {
    return (p / cell_).array().floor().cast<int>();
  }
  static int64_t hash(const Eigen::Vector3i& k) {
    return (static_cast<int64_t>(k.x()) * 73856093) ^ (static_cast<int64_t>(k.y()) * 19349663) ^
           (static_cast<int64_t>(k.z()) * 83492791);
  }
  int64_t key(const Eigen::Vector3d& p) const { return hash(cellOf(p)); }
  const Mesh& m_;
  double cell_;
  std::unordered_map<int64_t, std::vector<size_t>> cells_;
};

double verticalShare(const Mesh& m) {
  size_t n = 0;
  for (const auto& v : m.normals) n += std::abs(v.z()) > 0.8;
  return m.normals.empty() ? 0 : static_cast<double>(n) / m.normals.size();
}

struct FrameFigures {
  double vertical_share = 0, truth_vertical_share = 0;
  double normal_error_deg = 0;   // mean over reconstruction vertices with a true vertex in 1 cm
  double truth_to_rec_m = 0;     // mean over seen true vertices
};

FrameFigures compare(const Mesh& rec, const Mesh& truth, const std::vector<Camera>& cams) {
  FrameFigures f;
  f.vertical_share = verticalShare(rec);
  f.truth_vertical_share = verticalShare(truth);
  const VertexGrid grid(truth, 0.01);
  double sum = 0;
  size_t n = 0;
  for (size_t i = 0; i < rec.positions.size(); ++i) {
    const long j = grid.nearest(rec.positions[i].cast<double>(), 0.01);
    if (j < 0) continue;
    const double c = std::clamp<double>(rec.normals[i].normalized().dot(truth.normals[j].normalized()), -1, 1);
    sum += std::acos(c) * 180 / M_PI;
    ++n;
  }
  f.normal_error_deg = n ? sum / n : NAN;
  std::vector<reconstruct::DepthMap> depths;
  for (const Camera& c : cams) depths.push_back(reconstruct::renderDepth(truth, c, 1.0));
  const test::NearestSurface near(rec, 0.02);
  double dsum = 0;
  size_t dn = 0;
  for (const auto& q : truth.positions) {
    const Eigen::Vector3d p = q.cast<double>();
    bool seen = false;
    for (size_t c = 0; c < cams.size() && !seen; ++c) seen = reconstruct::visibleIn(depths[c], cams[c], p, 0.005);
    if (!seen) continue;
    dsum += near.query(p).distance;
    ++dn;
  }
  f.truth_to_rec_m = dn ? dsum / dn : NAN;
  return f;
}

Eigen::AlignedBox3d boxOf(const nlohmann::json& j) {
  return {Eigen::Vector3d(j["min"][0], j["min"][1], j["min"][2]),
          Eigen::Vector3d(j["max"][0], j["max"][1], j["max"][2])};
}

struct Run {
  nlohmann::json report;
  std::vector<FrameFigures> frames;
  double mean(double FrameFigures::*m) const {
    double s = 0;
    for (const auto& f : frames) s += f.*m;
    return s / frames.size();
  }
};

Run measure(const std::string& take_dir, const std::string& gt_take, const std::string& clip,
            double voxel) {
  Run r;
  r.report = reconstruct(take_dir, clip, voxel);
  const ClipReader clip_reader(clip);
  const TakeReader gt(gt_take);
  for (uint32_t f = 0; f < clip_reader.frameCount(); ++f) {
    Mesh rec = clip_reader.read(f).mesh;
    if (rec.normals.empty()) rec.computeNormals();
    Mesh truth = readPly(gt.groundTruthMeshPath(f));
    truth.computeNormals();
    r.frames.push_back(compare(rec, truth, gt.rig().cameras));
  }
  return r;
}

nlohmann::json runJson(const Run& r) {
  return {{"vertical_share", r.mean(&FrameFigures::vertical_share)},
          {"truth_vertical_share", r.mean(&FrameFigures::truth_vertical_share)},
          {"normal_error_deg", r.mean(&FrameFigures::normal_error_deg)},
          {"truth_to_reconstruction_m", r.mean(&FrameFigures::truth_to_rec_m)},
          {"surface_ms", r.report["mean_ms_per_frame"]["surface"]},
          {"capture_volume", r.report["capture_volume"]},
          {"capture_volume_source", r.report["capture_volume_source"]}};
}

nlohmann::json motionBench(const std::string& motion, const fs::path& work, uint32_t frames,
                           double voxel) {
  studio::SimRecordOptions rec;
  rec.motion = motion;
  rec.frames = frames;
  rec.fps = 5;  // 0.2 s apart: different poses
  rec.rig_path = configDir() + "/rig-small4.json";
  rec.progress = false;
  rec.out_dir = (work / (motion + "_studio8")).string();
  const std::string studio_take = rec.out_dir;
  rec.rig_path = configDir() + "/rig-studio8.json";
  rec.masks = false;
  studio::recordSimTake(rec);
  rec.rig_path = configDir() + "/rig-small4.json";
  rec.masks = true;
  rec.out_dir = (work / (motion + "_small4")).string();
  rec.noise_sigma = 2;
  rec.degrade.blur_sigma_px = 0.8;
  rec.degrade.exposure_spread_stops = 0.3;
  rec.degrade.exposure_drift_stops = 0.15;
  rec.degrade.lossy_video = true;
  studio::recordSimTake(rec);

  importer::ImportOptions imp = exportTake(rec.out_dir, work / (motion + "_files"), rec.fps);
  imp.out_dir = (work / (motion + "_imported")).string();
  importer::importFootage(imp);
  for (auto& c : imp.cameras)
    c.mask = rec.out_dir + "/ground_truth/masks/" + c.name + "/frame_%06d.png";
  imp.out_dir = (work / (motion + "_imported_truemasks")).string();
  importer::importFootage(imp);

  const Run seg = measure((work / (motion + "_imported")).string(), rec.out_dir,
                          (work / (motion + ".clip")).string(), voxel);
  const Run tm = measure((work / (motion + "_imported_truemasks")).string(), rec.out_dir,
                         (work / (motion + "_truemasks.clip")).string(), voxel);
  const nlohmann::json studio = reconstruct(studio_take, (work / (motion + "_studio8.clip")).string(), voxel);

  // The derived box against every true vertex of the take.
  const Eigen::AlignedBox3d box = boxOf(seg.report["capture_volume"]);
  const TakeReader gt(rec.out_dir);
  Eigen::AlignedBox3d truth_box;
  size_t outside = 0;
  for (uint32_t f = 0; f < frames; ++f)
    for (const auto& p : readPly(gt.groundTruthMeshPath(f)).positions) {
      truth_box.extend(p.cast<double>());
      outside += !box.contains(p.cast<double>());
    }
  nlohmann::json j = {{"motion", motion},
                      {"frames", frames},
                      {"segmented", runJson(seg)},
                      {"true_masks", runJson(tm)},
                      {"studio8_surface_ms", studio["mean_ms_per_frame"]["surface"]},
                      {"true_vertices_outside_volume", outside},
                      {"volume_over_truth_box", box.volume() / truth_box.volume()},
                      {"warnings", seg.report.value("warnings", nlohmann::json::array())}};
  const auto& s = j["segmented"];
  const auto& t = j["true_masks"];
  std::printf(
      "%s, %u frames, 4 cameras 640x480, %.3f m voxels:\n"
      "  capture volume (%s): %zu true vertices outside, %.2f x their box (bar 3)\n"
      "  |n_z| > 0.8: %.1f%% (true masks %.1f%%, ground truth %.1f%%; bar within 3 points)\n"
      "  normal error: %.2f deg (true masks %.2f; bar within 2)\n"
      "  truth -> reconstruction over the seen surface: %.2f mm (true masks %.2f; ratio %.2f, bar 1.3)\n"
      "  surface %.0f ms/frame (studio8 %.0f; ratio %.2f, bar 1.2)\n",
      motion.c_str(), frames, voxel, s["capture_volume_source"].dump().c_str(), outside,
      j["volume_over_truth_box"].get<double>(), 100 * s["vertical_share"].get<double>(),
      100 * t["vertical_share"].get<double>(), 100 * s["truth_vertical_share"].get<double>(),
      s["normal_error_deg"].get<double>(), t["normal_error_deg"].get<double>(),
      1e3 * s["truth_to_reconstruction_m"].get<double>(), 1e3 * t["truth_to_reconstruction_m"].get<double>(),
      s["truth_to_reconstruction_m"].get<double>() / t["truth_to_reconstruction_m"].get<double>(),
      s["surface_ms"].get<double>(), j["studio8_surface_ms"].get<double>(),
      s["surface_ms"].get<double>() / j["studio8_surface_ms"].get<double>());
  return j;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("real-camera conditions through foreign files and back (docs/reconstruction.md)");
  std::string work, report;
  uint32_t frames = 6;
  double voxel = 0.01;
  app.add_option("--work", work, "folder for the takes, files and clips (default: a temporary one)");
  app.add_option("--frames", frames, "frames per motion, 0.2 s apart")->capture_default_str();
  app.add_option("--voxel", voxel, "voxel size, metres")->capture_default_str();
  app.add_option("--report", report, "write the figures here as JSON");
  CLI11_PARSE(app, argc, argv);
  return runMain("real_camera_bench", [&] {
    const bool temp = work.empty();
    if (temp) work = (fs::temp_directory_path() / ("mugen_real_camera_" + std::to_string(::getpid()))).string();
    MUGEN_CHECK(!fs::exists(work) || fs::is_empty(work), "--work " + work, "must be empty or absent");
    nlohmann::json all = nlohmann::json::array();
    for (const char* m : {"walk", "wave"}) all.push_back(motionBench(m, work, frames, voxel));
    writeReport(report, {{"motions", all}});
    if (temp) fs::remove_all(work);
    return 0;
  });
}
