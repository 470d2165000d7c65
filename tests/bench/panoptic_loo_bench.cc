// Leave-one-out on real cameras: the CMU Panoptic "basketball" footage (../shared/data/
// panoptic-basketball) imported with its images and masks and reconstructed with no config;
// then for each of the chosen masked cameras and frames, the hull carved from the other masked
// cameras is rendered into the one left out: IoU of its silhouette with that camera's mask, and
// foreground PSNR of the mesh coloured from the others against that camera's real image.
// docs/reconstruction.md ("Real cameras: Panoptic leave-one-out") gives the method and figures.
//
//   panoptic_loo_bench [--data DIR] [--work DIR] [--take DIR] [--voxel 0.01] [--frames 0,15,30,45]
//                      [--cameras 1,4,7,11,16,19,22,25] [--report FILE]
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "capture/import/import.h"
#include "core/cli.h"
#include "core/error.h"
#include "core/progress.h"
#include "core/report.h"
#include "core/take.h"
#include "core/take_masks.h"
#include "preprocess/reconstruct/pipeline.h"

namespace {

using namespace mugen;
using namespace mugen::reconstruct;
namespace fs = std::filesystem;

std::vector<int> parseList(const std::string& text, const char* option) {
  std::vector<int> out;
  std::stringstream in(text);
  for (std::string p; std::getline(in, p, ',');) {
    MUGEN_CHECK(!p.empty() && p.find_first_not_of("0123456789") == std::string::npos, option,
                "'" << text << "' is not a comma-separated list of numbers");
    out.push_back(std::stoi(p));
  }
  MUGEN_CHECK(!out.empty(), option, "empty list");
  return out;
}

// The mesh rasterized into the camera: coverage and interpolated vertex colour per pixel centre
// (z-buffered, screen-space barycentrics; the footage is undistorted).
struct Render {
  Mask silhouette;
  Image colour;
};

Render renderMesh(const Mesh& mesh, const Camera& cam) {
  Render r{Mask(cam.width, cam.height), Image{}};
  r.colour.width = cam.width, r.colour.height = cam.height;
  r.colour.data.assign(r.colour.expectedSize(), 0);
  std::vector<float> depth(static_cast<size_t>(cam.width) * cam.height,
                           std::numeric_limits<float>::infinity());
  std::vector<Eigen::Vector3d> p(mesh.vertexCount());  // pixel x, y and camera depth
  for (size_t i = 0; i < p.size(); ++i) {
    const Eigen::Vector3d w = mesh.positions[i].cast<double>();
    Eigen::Vector2d px;
    const double z = (cam.cam_from_world * w).z();
    cam.project(w, &px);
    p[i] = Eigen::Vector3d(px.x(), px.y(), z);
  }
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d &a = p[t[0]], &b = p[t[1]], &c = p[t[2]];
    if (a.z() <= 0 || b.z() <= 0 || c.z() <= 0) continue;
    const double area = (b.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (b.y() - a.y());
    if (std::abs(area) < 1e-12) continue;
    const int x0 = std::max(0, static_cast<int>(std::ceil(std::min({a.x(), b.x(), c.x()}))));
    const int x1 = std::min(cam.width - 1, static_cast<int>(std::floor(std::max({a.x(), b.x(), c.x()}))));
    const int y0 = std::max(0, static_cast<int>(std::ceil(std::min({a.y(), b.y(), c.y()}))));
    const int y1 = std::min(cam.height - 1, static_cast<int>(std::floor(std::max({a.y(), b.y(), c.y()}))));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const double wa = ((b.x() - x) * (c.y() - y) - (c.x() - x) * (b.y() - y)) / area;
        const double wb = ((c.x() - x) * (a.y() - y) - (a.x() - x) * (c.y() - y)) / area;
        const double wc = 1 - wa - wb;
        if (wa < 0 || wb < 0 || wc < 0) continue;
        const float z = static_cast<float>(wa * a.z() + wb * b.z() + wc * c.z());
        const size_t k = static_cast<size_t>(y) * cam.width + x;
        if (z >= depth[k]) continue;
        depth[k] = z;
        r.silhouette.data[k] = 255;
        for (int ch = 0; ch < 3; ++ch)
          r.colour.data[3 * k + ch] = static_cast<uint8_t>(std::lround(
              wa * mesh.colors[t[0]][ch] + wb * mesh.colors[t[1]][ch] + wc * mesh.colors[t[2]][ch]));
      }
  }
  return r;
}

// PSNR over the union of the two foregrounds, each image black outside its own foreground.
double foregroundPsnr(const Render& r, const Image& real, const Mask& truth) {
  double se = 0;
  size_t n = 0;
  for (size_t k = 0; k < truth.data.size(); ++k) {
    const bool t = truth.data[k] != 0, m = r.silhouette.data[k] != 0;
    if (!t && !m) continue;
    for (int ch = 0; ch < 3; ++ch) {
      const double a = t ? real.data[3 * k + ch] : 0, b = m ? r.colour.data[3 * k + ch] : 0;
      se += (a - b) * (a - b);
    }
    n += 3;
  }
  return n == 0 ? 0 : 10 * std::log10(255.0 * 255.0 / (se / n));
}

Mask thresholded(const Image& m) {
  Mask out(m.width, m.height);
  for (size_t i = 0; i < out.data.size(); ++i) out.data[i] = m.data[i] >= 128 ? 255 : 0;
  return out;
}

struct Args {
  std::string data = std::string(MUGEN_SHARED_DATA) + "/panoptic-basketball";
  std::string work, take, report, frames = "0,15,30,45", cameras = "1,4,7,11,16,19,22,25";
  double voxel = 0.01;
};

std::string importTake(const Args& a, const std::string& take) {
  importer::ImportOptions o;
  for (const auto& e : fs::directory_iterator(a.data + "/masks")) {
    const std::string n = e.path().filename().string();
    importer::ImportCameraSpec s;
    s.name = n;
    s.video = a.data + "/images/" + n + "/%06d.jpg";
    s.mask = a.data + "/masks/" + n + "/%06d.png";
    s.calibration = a.data + "/calibration/" + n + ".yml";
    o.cameras.push_back(s);
  }
  std::sort(o.cameras.begin(), o.cameras.end(),
            [](const auto& x, const auto& y) { return std::stoi(x.name) < std::stoi(y.name); });
  o.world_up = "-y";
  o.frames = std::make_pair(0u, 60u);
  o.out_dir = take;
  o.progress = false;
  importer::importFootage(o);
  return take;
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  CLI::App app("Panoptic leave-one-out: silhouette IoU and foreground PSNR on real cameras");
  app.add_option("--data", a.data, "the panoptic-basketball folder")->capture_default_str();
  app.add_option("--work", a.work, "folder for the take and clip (default: a temporary one)");
  app.add_option("--take", a.take, "an existing import of the data (skips the import)");
  app.add_option("--voxel", a.voxel, "voxel size in metres")->capture_default_str();
  app.add_option("--frames", a.frames, "frames evaluated")->capture_default_str();
  app.add_option("--cameras", a.cameras, "masked cameras left out in turn")->capture_default_str();
  app.add_option("--report", a.report, "write the figures as JSON here");
  CLI11_PARSE(app, argc, argv);
  return runMain("panoptic_loo_bench", [&] {
    MUGEN_CHECK(fs::is_directory(a.data + "/masks"), a.data, "no Panoptic data here (--data)");
    MUGEN_CHECK(a.voxel > 0, "--voxel", "must be positive");
    const std::vector<int> frames = parseList(a.frames, "--frames");
    const std::vector<int> left_out = parseList(a.cameras, "--cameras");
    const std::string work = a.work.empty() ? (fs::temp_directory_path() / "mugen-panoptic-loo").string() : a.work;
    fs::remove_all(work);
    fs::create_directories(work);

    // 1. Import and reconstruct the whole take, as a user would, with no config.
    Stopwatch sw;
    const std::string take_dir = a.take.empty() ? importTake(a, work + "/take") : a.take;
    const double import_s = sw.seconds();
    ReconstructOptions ro;
    ro.take_dir = take_dir;
    ro.out_path = work + "/basketball.clip";
    ro.voxel_size = a.voxel;
    ro.progress = false;
    const nlohmann::json full = reconstructTake(ro, ReconstructConfig{});
    std::printf("import %.1f s; reconstruct %u frames at %.3f m: %.1f s, closed %d, capture volume %s (%s)\n",
                import_s, full["frames_written"].get<unsigned>(), a.voxel,
                full["total_s"].get<double>(), full["frames_closed"].get<int>(),
                full["capture_volume"].dump().c_str(),
                full["capture_volume_source"].get<std::string>().c_str());
    const auto& lo = full["capture_volume"]["min"];
    const auto& hi = full["capture_volume"]["max"];
    const Eigen::AlignedBox3d volume(Eigen::Vector3d(lo[0], lo[1], lo[2]),
                                     Eigen::Vector3d(hi[0], hi[1], hi[2]));

    // 2. Leave one out.
    TakeReader take(take_dir);
    ReconstructConfig config;
    config.carve.voxel_size = a.voxel;
    config.segment.method = SegmentParams::Method::kMask;
    nlohmann::json per_camera = nlohmann::json::array();
    double worst_iou = 1, psnr_sum = 0;
    size_t psnr_n = 0;
    for (int l : left_out) {
      const int li = take.cameraIndex(std::to_string(l));
      MUGEN_CHECK(li >= 0 && take.info().cameras[li].masks, "--cameras",
                  "camera " << l << " is not a masked camera of the take");
      Rig rig;
      rig.name = "loo";
      std::vector<size_t> used;
      for (size_t c = 0; c < take.cameraCount(); ++c)
        if (static_cast<int>(c) != li) {
          rig.cameras.push_back(take.rig().at(take.info().cameras[c].name));
          used.push_back(c);
        }
      const Camera& cam = take.rig().at(take.info().cameras[li].name);
      nlohmann::json rows = nlohmann::json::array();
      double iou_sum = 0, cam_psnr = 0;
      for (int f : frames) {
        FrameInput in;
        in.frame = static_cast<uint32_t>(f);
        for (size_t c : used) {
          in.images.push_back(toRgb8(*take.readImage(in.frame, c)));
          in.plates.emplace_back();
          in.masks.push_back(*readTakeMask(take, c, in.frame));
        }
        const FrameOutput out = reconstructFrame(rig, in, config, volume);
        const Render r = renderMesh(out.clip_frame.mesh, cam);
        const Mask truth = thresholded(*readTakeMask(take, li, in.frame));
        const double iou = maskIoU(r.silhouette, truth);
        const double psnr = foregroundPsnr(r, toRgb8(*take.readImage(in.frame, li)), truth);
        rows.push_back({{"frame", f}, {"iou", iou}, {"psnr_db", psnr}});
        iou_sum += iou;
        cam_psnr += psnr;
        worst_iou = std::min(worst_iou, iou);
      }
      const double n = static_cast<double>(frames.size());
      psnr_sum += cam_psnr;
      psnr_n += frames.size();
      std::printf("camera %2d: IoU mean %.4f, PSNR mean %.2f dB\n", l, iou_sum / n, cam_psnr / n);
      per_camera.push_back({{"camera", l}, {"iou_mean", iou_sum / n}, {"psnr_db_mean", cam_psnr / n},
                            {"frames", rows}});
    }
    double worst_cam = 1;
    for (const auto& c : per_camera) worst_cam = std::min(worst_cam, c["iou_mean"].get<double>());
    std::printf("worst camera IoU %.4f (worst single frame %.4f); mean foreground PSNR %.2f dB\n",
                worst_cam, worst_iou, psnr_sum / psnr_n);
    nlohmann::json report = {{"voxel_size", a.voxel},
                             {"import_s", import_s},
                             {"reconstruct", {{"frames_written", full["frames_written"]},
                                              {"frames_closed", full["frames_closed"]},
                                              {"total_s", full["total_s"]},
                                              {"mean_ms_per_frame", full["mean_ms_per_frame"]},
                                              {"capture_volume", full["capture_volume"]},
                                              {"capture_volume_derived", full.value("capture_volume_derived", nlohmann::json())}}},
                             {"left_out", per_camera},
                             {"worst_camera_iou", worst_cam},
                             {"worst_frame_iou", worst_iou},
                             {"mean_psnr_db", psnr_sum / psnr_n}};
    writeReport(a.report, report);
    return 0;
  });
}
