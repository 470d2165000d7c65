#include "preprocess/reconstruct/commands.h"

#include <openvdb/io/File.h>

#include <CLI/CLI.hpp>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>

#include "core/cli.h"
#include <Eigen/Geometry>  // core/mesh.h needs AlignedBox3f

#include "core/clip.h"
#include "core/error.h"
#include "core/fileio.h"
#include "core/report.h"
#include "core/take.h"
#include "preprocess/cluster/chunk.h"
#include "preprocess/reconstruct/carve.h"
#include "preprocess/reconstruct/follow.h"
#include "preprocess/reconstruct/pipeline.h"
#include "preprocess/reconstruct/segment.h"
#include "preprocess/skeleton/skeleton_from_volume.h"

namespace mugen::reconstruct {
namespace {

// SIGINT / SIGTERM to a follower: stop, report how far it got.
std::atomic<bool> g_follow_stop{false};
void onFollowSignal(int) { g_follow_stop = true; }

// CLI11 callbacks cannot return a status: errors are printed the house way and the exit code
// travels out as a RuntimeError, which CLI11 passes on silently.
void runOrExit(const std::function<int()>& body) {
  const int rc = runMain("preprocess", body);
  if (rc != 0) throw CLI::RuntimeError(rc);
}

// Every frame's voxel grid is thinned by the skeleton stage as it is reconstructed.
SkeletonHook skeletonHook() {
  return [](const std::vector<uint8_t>& volume, const std::string& where) {
    skeleton::SkeletonStats stats;
    Skeleton s = skeleton::skeletonFromVdbStream(volume, skeleton::SkeletonOptions{}, &stats, where);
    if (stats.bodies.size() > 1) {
      std::string others;
      for (size_t i = 1; i < stats.bodies.size(); ++i) {
        const auto& b = stats.bodies[i];
        others += fmt::format("{}{} voxels at ({:.2f}, {:.2f}, {:.2f})", i > 1 ? "; " : "",
                              b.voxels, b.centre.x(), b.centre.y(), b.centre.z());
      }
      const auto& p = stats.bodies[0];
      spdlog::info("{}: {} bodies; the skeleton is the largest's ({} voxels at ({:.2f}, {:.2f}, "
                   "{:.2f})), the others: {}",
                   where, stats.bodies.size(), p.voxels, p.centre.x(), p.centre.y(), p.centre.z(),
                   others);
    }
    return s;
  };
}

void writeVdbAtomic(const std::string& path, const HullGrid& hull) {
  const std::string tmp = path + ".tmp-" + std::to_string(::getpid());
  try {
    openvdb::io::File f(tmp);
    openvdb::GridCPtrVec grids;
    grids.push_back(hull.copyGrid());
    f.write(grids);
    f.close();
  } catch (const openvdb::Exception& e) {
    std::filesystem::remove(tmp);
    throw Error(path, std::string("cannot write: ") + e.what());
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp);
    throw Error(path, "cannot rename into place: " + ec.message());
  }
}

}  // namespace

void addReconstructCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "reconstruct",
      "Reconstructs every frame of a take (silhouettes, visual hull, coloured mesh, skeleton) "
      "into a clip file.");
  struct Args {
    std::string take, out, config, report, frames, masks;
    double voxel = 0;
    int threads = 0;
    bool chunk = false, follow = false;
  };
  auto args = std::make_shared<Args>();
  cmd->add_option("TAKE_DIR", args->take, "Take folder (take.json, rig.json, frames/)")
      ->required();
  cmd->add_option("--out", args->out, "Clip file to write")->required();
  cmd->add_option("--voxel-size", args->voxel, "Voxel edge in metres (overrides the config)");
  cmd->add_option("--frames", args->frames, "Frame range A:B (B exclusive), A: or A");
  cmd->add_option("--threads", args->threads, "Worker threads (default: all cores)");
  cmd->add_option("--config", args->config, "Reconstruction config JSON (docs/reconstruction.md)");
  cmd->add_option("--masks", args->masks, "Also write every silhouette as DIR/frame_N/<cam>.png");
  cmd->add_option("--report", args->report, "Write a JSON report of timings and counts here");
  cmd->add_flag("--chunk", args->chunk,
                "The clip is one chunk of the take (with --frames): also write OUT.chunk.json, which "
                "`merge` reads (docs/cluster.md)");
  cmd->add_flag("--follow", args->follow,
                "Reconstruct the take while it is being recorded, a few frames behind; finish the clip when the "
                "take ends (docs/reconstruction.md)");
  cmd->callback([args] {
    runOrExit([&] {
      ReconstructConfig config;
      if (!args->config.empty()) config = ReconstructConfig::load(args->config);
      ReconstructOptions opt;
      opt.take_dir = args->take;
      opt.out_path = args->out;
      if (args->voxel != 0) opt.voxel_size = args->voxel;
      if (!args->frames.empty()) parseFrameRange(args->frames, &opt.first_frame, &opt.end_frame);
      MUGEN_CHECK(args->threads >= 0, "--threads", "must not be negative");
      opt.threads = args->threads;
      opt.masks_dir = args->masks;
      // A chunk run again must not pair its new clip with an earlier run's manifest.
      if (args->chunk) std::filesystem::remove(cluster::manifestPath(args->out));
      MUGEN_CHECK(!(args->follow && (args->chunk || !args->masks.empty())), "--follow",
                  "cannot be combined with --chunk or --masks");
      FollowOptions follow;
      if (args->follow) {
        follow.stop = &g_follow_stop;
        ::signal(SIGINT, onFollowSignal);
        ::signal(SIGTERM, onFollowSignal);
      }
      const nlohmann::json report = args->follow ? followTake(opt, config, skeletonHook(), follow)
                                                 : reconstructTake(opt, config, skeletonHook());
      writeReport(args->report, report);
      if (args->follow && report["follow"].value("stopped", false))
        throw Error(args->take, fmt::format("--follow stopped by a signal with {} frame sets reconstructed, {} behind the "
                                            "recording; no clip written",
                                            report["follow"]["frames_reconstructed"].get<uint32_t>(),
                                            report["follow"]["behind_when_stopped_frames"].get<uint32_t>()));
      if (args->chunk) {
        const uint32_t take_frames = TakeReader(args->take).frameCount();
        cluster::writeManifest(args->out, cluster::manifestFromReport(report, args->take, take_frames, opt.first_frame,
                                                                      opt.end_frame.value_or(take_frames)));
      }
      spdlog::info("wrote {} frames to {} ({} skipped)", report["frames_written"].get<int>(),
                   args->out, report["frames_skipped"].get<int>());
      return 0;
    });
  });
}

void addExportCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "export", "Writes one frame of a clip as files for inspection: mesh (PLY), skeleton "
                "(JSON), voxel grid (.vdb), silhouettes (PNG, re-segmented from the take).");
  struct Args {
    std::string clip, mesh, skeleton, silhouettes, volume, take, config, report;
    uint32_t frame = 0;
  };
  auto args = std::make_shared<Args>();
  cmd->add_option("CLIP_FILE", args->clip, "Clip file")->required();
  cmd->add_option("--frame", args->frame, "Frame index within the clip")->required();
  cmd->add_option("--mesh", args->mesh, "Write the coloured mesh as PLY");
  cmd->add_option("--skeleton", args->skeleton, "Write the skeleton as JSON");
  cmd->add_option("--volume", args->volume, "Write the voxel grid as an OpenVDB file");
  cmd->add_option("--silhouettes", args->silhouettes,
                  "Write each camera's silhouette (<cam>.png) and the hull's reprojection "
                  "(<cam>_hull.png) into this folder; needs --take");
  cmd->add_option("--take", args->take, "The take the clip was reconstructed from");
  cmd->add_option("--config", args->config, "The reconstruction config used (segmentation)");
  cmd->add_option("--report", args->report, "Write a JSON report here");
  cmd->callback([args] {
    runOrExit([&] {
      ClipReader clip(args->clip);
      MUGEN_CHECK(args->frame < clip.frameCount(), args->clip,
                  "frame " << args->frame << " requested, the clip has " << clip.frameCount());
      const bool need_volume = !args->volume.empty() || !args->silhouettes.empty();
      const ClipFrame f = clip.read(args->frame, need_volume);
      nlohmann::json report = {{"command", "export"},
                               {"clip", args->clip},
                               {"frame", args->frame},
                               {"source_frame", f.source_frame}};
      const std::string where = args->clip + " frame " + std::to_string(args->frame);
      if (!args->mesh.empty()) {
        writePly(args->mesh, f.mesh);
        report["mesh"] = {{"path", args->mesh},
                          {"vertices", f.mesh.vertexCount()},
                          {"triangles", f.mesh.triangleCount()}};
      }
      if (!args->skeleton.empty()) {
        writeJsonAtomic(args->skeleton, toJson(f.skeleton));
        report["skeleton"] = {{"path", args->skeleton}, {"valid", f.skeleton.valid}};
      }
      HullGrid::Ptr hull;
      if (need_volume && !f.volume.empty()) hull = hullFromBytes(f.volume, where);
      if (!args->volume.empty()) {
        MUGEN_CHECK(hull, where, "the clip keeps no voxel grid for this frame");
        writeVdbAtomic(args->volume, *hull);
        report["volume"] = {{"path", args->volume}, {"voxels", hull->activeVoxelCount()}};
      }
      if (!args->silhouettes.empty()) {
        MUGEN_CHECK(!args->take.empty(), "--silhouettes",
                    "needs --take TAKE_DIR: silhouettes are recomputed from the take's images");
        ReconstructConfig config;
        if (!args->config.empty()) config = ReconstructConfig::load(args->config);
        TakeReader take(args->take);
        const auto set = take.readSet(f.source_frame);
        std::filesystem::create_directories(args->silhouettes);
        nlohmann::json cams = nlohmann::json::array();
        for (size_t c = 0; c < take.cameraCount(); ++c) {
          const std::string name = take.info().cameras[c].name;
          const Camera& cam = take.rig().at(name);
          const std::string cw = "frame " + std::to_string(f.source_frame) + " camera " + name;
          MUGEN_CHECK(set[c].has_value(), cw, "image missing from the frame set");
          const Image img = toRgb8(*set[c]);
          const auto plate_raw = take.background(c);
          Image plate;
          if (plate_raw) plate = toRgb8(*plate_raw);
          const Mask m = segment(img, plate_raw ? &plate : nullptr, config.segmentFor(name), cw);
          const auto base = std::filesystem::path(args->silhouettes);
          writeMaskPng((base / (name + ".png")).string(), m);
          nlohmann::json cj = {{"camera", name}, {"foreground_px", m.count()}};
          if (hull) {
            const Mask h = projectHull(*hull, cam);
            writeMaskPng((base / (name + "_hull.png")).string(), h);
            cj["hull_iou"] = maskIoU(m, h);
          }
          cams.push_back(cj);
        }
        report["silhouettes"] = cams;
      }
      writeReport(args->report, report);
      return 0;
    });
  });
}

}  // namespace mugen::reconstruct
