#include "capture/calibrate/commands.h"

#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "capture/calibrate/extrinsics.h"
#include "capture/calibrate/intrinsics.h"
#include "capture/calibrate/top_view.h"
#include "capture/studio/calib_record.h"
#include "core/cli.h"
#include "core/error.h"
#include "core/report.h"

namespace mugen::calib {

namespace fs = std::filesystem;

namespace {

DetectMethod parseMethod(const std::string& m) {
  if (m == "classic") return DetectMethod::kClassic;
  if (m == "sb") return DetectMethod::kSectorBased;
  throw Error("--detector", "'" + m + "': expected classic or sb");
}

void addIntrinsics(CLI::App& calibrate) {
  struct Args {
    std::string images, board, out, report, name, method = "classic";
    double max_edge = 4.0;
    int min_views = 4;
  };
  static Args a;
  auto* cmd = calibrate.add_subcommand(
      "intrinsics", "calibrate one camera's intrinsics (focal lengths, principal point, k1 k2 p1 "
                    "p2 k3) from pictures of the board");
  cmd->add_option("--images", a.images, "folder of the camera's pictures of the board")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--board", a.board,
                  "board SPEC: checker:COLSxROWS:SQUARE_M[:margin=M][:thickness=M] (inner "
                  "corners, metres) or a .json file; see docs/calibration.md")
      ->required();
  cmd->add_option("--out", a.out, "CAMERA.json to write (a rig.json holding this camera)")->required();
  cmd->add_option("--name", a.name, "camera name (default: the images folder's name)");
  cmd->add_option("--detector", a.method, "classic (findChessboardCorners + cornerSubPix) or sb")
      ->capture_default_str();
  cmd->add_option("--max-edge-width", a.max_edge,
                  "reject views whose board edges are wider than this (blurry), pixels")
      ->capture_default_str();
  cmd->add_option("--min-views", a.min_views, "fewest usable views")->capture_default_str();
  cmd->add_option("--report", a.report, "write a JSON summary (per-view errors, coverage) here");
  cmd->callback([] {
    const int rc = runMain("capture", [] {
      Stopwatch clock;
      const BoardSpec board = parseBoardSpec(a.board);
      IntrinsicsOptions o;
      o.camera_name = a.name.empty() ? fs::path(a.images).lexically_normal().filename().string() : a.name;
      if (o.camera_name.empty() || o.camera_name == ".")
        o.camera_name = fs::absolute(a.images).parent_path().filename().string();
      o.detect.method = parseMethod(a.method);
      o.detect.max_edge_width_px = a.max_edge;
      o.min_views = a.min_views;
      const IntrinsicsResult r = calibrateIntrinsicsFromImages(a.images, board, o);
      Rig one;
      one.name = r.camera.name;
      one.cameras = {r.camera};
      one.save(a.out);
      nlohmann::json j = toJson(r);
      j["images"] = a.images;
      j["board"] = board.text();
      j["out"] = a.out;
      j["seconds"] = clock.seconds();
      writeReport(a.report, j);
      std::printf("%s: fx %.2f fy %.2f cx %.2f cy %.2f, k %.4f %.4f %.5f %.5f %.4f; RMS %.3f px "
                  "over %d of %zu views\n",
                  r.camera.name.c_str(), r.camera.fx, r.camera.fy, r.camera.cx, r.camera.cy,
                  r.camera.distortion.k1, r.camera.distortion.k2, r.camera.distortion.p1,
                  r.camera.distortion.p2, r.camera.distortion.k3, r.rms_px, r.used_views,
                  r.views.size());
      for (const std::string& w : r.warnings) std::printf("warning: %s\n", w.c_str());
      return 0;
    });
    if (rc) throw CLI::RuntimeError(rc);
  });
}

void addExtrinsics(CLI::App& calibrate) {
  struct Args {
    std::string take, board, intrinsics, out, report, top_view, method = "classic";
    uint32_t floor_frame = 0;
    std::string refine = "pinhole";
  };
  static Args a;
  auto* cmd = calibrate.add_subcommand(
      "extrinsics", "calibrate the whole rig from a take of the board moved through the volume "
                    "(frame set --floor-frame: the board lying on the floor, which fixes the world)");
  cmd->add_option("--take", a.take, "calibration take folder")->required()->check(CLI::ExistingDirectory);
  cmd->add_option("--board", a.board, "board SPEC (see calibrate intrinsics --help)")->required();
  cmd->add_option("--intrinsics", a.intrinsics, "folder of <camera>.json from calibrate intrinsics")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--out", a.out, "RIG.json to write")->required();
  cmd->add_option("--floor-frame", a.floor_frame, "frame set with the board on the floor")
      ->capture_default_str();
  cmd->add_option("--refine-intrinsics", a.refine,
                  "what the bundle adjustment may change of each camera's intrinsics: none, "
                  "pinhole (fx fy cx cy) or all (with k1 k2 p1 p2 k3)")
      ->capture_default_str()
      ->check(CLI::IsMember({"none", "pinhole", "all"}));
  cmd->add_option("--detector", a.method, "classic or sb")->capture_default_str();
  cmd->add_option("--top-view", a.top_view,
                  "PNG of the rig from above with the capture volume and each camera's coverage "
                  "(default: RIG-top.png beside --out)");
  cmd->add_option("--report", a.report,
                  "write a JSON report (per-camera RMS, shared views, coverage) here");
  cmd->callback([] {
    const int rc = runMain("capture", [] {
      Stopwatch clock;
      const BoardSpec board = parseBoardSpec(a.board);
      ExtrinsicsOptions o;
      o.floor_frame = a.floor_frame;
      o.refine = a.refine == "none"      ? RefineIntrinsics::kNone
                 : a.refine == "pinhole" ? RefineIntrinsics::kPinhole
                                         : RefineIntrinsics::kAll;
      o.detect.method = parseMethod(a.method);
      const Rig take_rig = Rig::load((fs::path(a.take) / "rig.json").string());
      const std::vector<Camera> intr = loadIntrinsics(a.intrinsics, take_rig);
      const ExtrinsicsResult r = calibrateExtrinsics(a.take, board, intr, o);
      r.rig.save(a.out);
      std::string png = a.top_view;
      if (png.empty()) {
        fs::path p(a.out);
        png = (p.parent_path() / (p.stem().string() + "-top.png")).string();
      }
      writeRigTopView(r.rig, png);
      nlohmann::json j = toJson(r);
      j["take"] = a.take;
      j["board"] = board.text();
      j["out"] = a.out;
      j["top_view_png"] = png;
      j["refine_intrinsics"] = a.refine;
      j["seconds"] = clock.seconds();
      writeReport(a.report, j);
      std::printf("%s: %zu cameras from %u of %u frame sets (reference %s), RMS %.3f px\n",
                  a.out.c_str(), r.rig.cameras.size(), r.frames_used, r.frames,
                  r.reference_camera.c_str(), r.rms_px);
      for (const CameraQuality& q : r.cameras)
        std::printf("  %-8s %3d views  RMS %.3f px  max %.3f px  from %-8s  sees %3.0f %% of the volume\n",
                    q.name.c_str(), q.views, q.rms_px, q.max_px, q.initialized_from.c_str(),
                    100 * q.volume_coverage);
      std::printf("top view: %s\n", png.c_str());
      return 0;
    });
    if (rc) throw CLI::RuntimeError(rc);
  });
}

void addRecordCalibration(CLI::App& app) {
  struct Args {
    studio::CalibrationRecordOptions o;
    std::string board = "checker:9x6:0.1", report;
    bool no_room = false;
  };
  static Args a;
  auto* cmd = app.add_subcommand(
      "record-calibration",
      "virtual studio: record a calibration take (the board on the floor, then moved through the "
      "volume) and/or per-camera intrinsics images, with the true board poses");
  cmd->add_option("--rig", a.o.rig_path, "rig.json to film through")->required()->check(CLI::ExistingFile);
  cmd->add_option("--board", a.board, "board SPEC")->capture_default_str();
  cmd->add_option("--out", a.o.take_dir, "calibration take folder to create");
  cmd->add_option("--poses", a.o.poses, "board poses after the floor pose")->capture_default_str();
  cmd->add_option("--intrinsics-images", a.o.intrinsics_dir,
                  "folder to write <camera>/view_NNN.png into (views filling the picture)");
  cmd->add_option("--views", a.o.views, "intrinsics views per camera")->capture_default_str();
  cmd->add_option("--cameras", a.o.cameras, "only these cameras' intrinsics images");
  cmd->add_option("--noise", a.o.noise_sigma, "sensor noise, sigma in 8-bit levels")->capture_default_str();
  cmd->add_option("--supersample", a.o.supersample, "samples per axis on board edges")
      ->capture_default_str()
      ->check(CLI::Range(1, 32));
  cmd->add_option("--seed", a.o.seed, "pose and noise seed")->capture_default_str();
  cmd->add_flag("--no-room", a.no_room, "plain grey background instead of the studio's room");
  cmd->add_option("--report", a.report, "write a JSON summary here");
  cmd->callback([] {
    const int rc = runMain("capture", [] {
      a.o.board = parseBoardSpec(a.board);
      a.o.room = !a.no_room;
      const studio::CalibrationRecordResult r = studio::recordCalibration(a.o);
      nlohmann::json j = toJson(r);
      j["board"] = a.o.board.text();
      j["rig"] = a.o.rig_path;
      if (!a.o.take_dir.empty()) j["take"] = a.o.take_dir;
      if (!a.o.intrinsics_dir.empty()) j["intrinsics_images"] = a.o.intrinsics_dir;
      writeReport(a.report, j);
      std::printf("recorded %u frame sets x %zu cameras, %u intrinsics images (%.1f s)\n",
                  r.frame_sets, r.cameras, r.intrinsics_images, r.seconds);
      return 0;
    });
    if (rc) throw CLI::RuntimeError(rc);
  });
}

}  // namespace

void addCalibrateCommands(CLI::App& app) {
  auto* calibrate = app.add_subcommand("calibrate", "calibrate cameras: intrinsics, then the rig");
  calibrate->require_subcommand(1);
  addIntrinsics(*calibrate);
  addExtrinsics(*calibrate);
  addRecordCalibration(app);
}

}  // namespace mugen::calib
