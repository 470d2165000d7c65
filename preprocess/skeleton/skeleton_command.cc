#include "preprocess/skeleton/skeleton_command.h"

#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>

#include "core/cli.h"
#include "core/clip.h"
#include "core/error.h"
#include "core/fileio.h"
#include "core/progress.h"
#include "core/report.h"
#include "preprocess/skeleton/picture.h"

namespace fs = std::filesystem;

namespace mugen::skeleton {

nlohmann::json frameSkeletonJson(const Skeleton& s, uint32_t frame, uint32_t source_frame,
                                 double timestamp) {
  return {{"frame", frame},
          {"source_frame", source_frame},
          {"timestamp", timestamp},
          {"parts", s.parts.size()},
          {"endpoints", s.endpointCount()},
          {"junctions", s.junctionCount()},
          {"loops", skeletonLoops(s)},
          {"components", skeletonComponents(s)},
          {"skeleton", toJson(s)}};
}

nlohmann::json exportSkeletons(const ExportSkeletonOptions& o) {
  Stopwatch clock;
  const ClipReader clip(o.clip);
  const int n = int(clip.frameCount());
  const int first = std::max(0, o.first);
  const int last = o.last < 0 ? n - 1 : std::min(o.last, n - 1);
  MUGEN_CHECK(first <= last, o.clip,
              "frame range " << o.first << ".." << o.last << " is empty (the clip has " << n
                             << " frames)");
  std::error_code ec;
  fs::create_directories(o.out, ec);
  MUGEN_CHECK(!ec, o.out, "cannot create the folder: " << ec.message());
  nlohmann::json frames = nlohmann::json::array();
  Progress progress("skeletons", size_t(last - first + 1));
  for (int i = first; i <= last; ++i) {
    const std::string where = o.clip + " frame " + std::to_string(i);
    SkeletonStats stats;
    ClipFrame frame = clip.read(uint32_t(i), o.recompute);
    if (o.recompute) {
      MUGEN_CHECK(!frame.volume.empty(), where,
                  "--recompute needs the frame's volume, and this clip stores none");
      frame.skeleton = skeletonFromVdbStream(frame.volume, o.skeleton, &stats, where);
    }
    char name[64];
    std::snprintf(name, sizeof name, "frame_%06d", i);
    nlohmann::json j =
        frameSkeletonJson(frame.skeleton, uint32_t(i), frame.source_frame, frame.timestamp);
    if (o.recompute) j["fused"] = stats.graph.fused;
    writeJsonAtomic((fs::path(o.out) / (std::string(name) + ".skeleton.json")).string(), j);
    if (o.pictures)
      writeSkeletonPicture((fs::path(o.out) / (std::string(name) + ".png")).string(), frame.mesh,
                           frame.skeleton);
    nlohmann::json summary = j;
    summary.erase("skeleton");
    summary["valid"] = frame.skeleton.valid;
    if (o.recompute) summary["bodies"] = toJson(stats)["bodies"];
    frames.push_back(summary);
    progress.tick();
  }
  progress.finish();
  nlohmann::json report = {{"command", "skeleton"}, {"clip", o.clip},         {"out", o.out},
                           {"frames", frames},      {"recomputed", o.recompute},
                           {"seconds", clock.seconds()}};
  writeJsonAtomic((fs::path(o.out) / "skeletons.json").string(), report);
  writeReport(o.report, report);
  return report;
}

void addSkeletonCommand(CLI::App& app) {
  auto opt = std::make_shared<ExportSkeletonOptions>();
  CLI::App* sub = app.add_subcommand(
      "skeleton",
      "Writes every frame's skeleton of a clip as JSON (nodes, parts, counts) into DIR, with --png "
      "also a picture of it over the mesh from two views; --recompute thins the frames' stored "
      "volumes again instead of reading the stored skeletons.");
  sub->add_option("clip", opt->clip, "clip file (mugen-preprocess reconstruct output)")->required();
  sub->add_option("--out", opt->out, "folder to write (created if missing)")->required();
  sub->add_flag("--png", opt->pictures, "also write frame_NNNNNN.png: skeleton over mesh, two views");
  sub->add_flag("--recompute", opt->recompute, "thin the stored volumes again");
  sub->add_option("--first", opt->first, "first frame")->capture_default_str();
  sub->add_option("--last", opt->last, "last frame (-1: the clip's last)")->capture_default_str();
  sub->add_option("--spur-ratio", opt->skeleton.graph.spur_ratio,
                  "prune spurs shorter than this many times the body's radius at their junction")
      ->capture_default_str();
  sub->add_option("--report", opt->report, "write a JSON summary of the run here");
  sub->callback([opt] {
    const int rc = runMain("preprocess", [&] {
      exportSkeletons(*opt);
      return 0;
    });
    if (rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace mugen::skeleton
