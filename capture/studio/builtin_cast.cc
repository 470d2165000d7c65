// `mugen-capture cast`: lists seeded built-in performers and renders them, headless, into one
// picture sheet (docs/actors.md shows seeds 1-20 this way): each performer in the studio's room,
// seen from the front and from behind, all at one scale so heights compare.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <optional>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "capture/studio/builtin_actor.h"
#include "capture/studio/builtin_cast.h"
#include "capture/studio/renderer.h"
#include "capture/studio/rig_builder.h"
#include "core/cli.h"
#include "core/error.h"
#include "core/fileio.h"
#include "core/report.h"

namespace mugen::studio {
namespace {

struct CastArgs {
  uint64_t first = 1, count = 20;
  std::string sheet, report;
  std::string motion = "idle";
  double time_s = 0;
  int columns = 10;
  int tile_width = 100, tile_height = 172;
};

// Two cameras 3.2 m away at chest height, one in front of the actor (it faces -Y), one behind.
Rig sheetRig(const CastArgs& a) {
  RingRigSpec spec;
  spec.name = "cast-sheet";
  spec.cameras = 2;
  spec.ring_radii_m = {3.2};
  spec.camera_heights_m = {1.1};
  spec.aim_heights_m = {0.92};
  spec.azimuths_deg = {-90, 90};
  spec.width = a.tile_width;
  spec.height = a.tile_height;
  spec.hfov_deg = 2 * std::atan(0.55 * a.tile_width / a.tile_height * 2.1 / 3.2) * 180 / M_PI;
  spec.distortion = {};
  return makeRingRig(spec);
}

int runCast(const CastArgs& a) {
  MUGEN_CHECK(a.count >= 1 && a.count <= 200, "cast --count", "count " << a.count << " is not 1-200");
  MUGEN_CHECK(a.columns >= 1, "cast --columns", "columns must be >= 1");
  const Rig rig = sheetRig(a);
  std::optional<StudioRenderer> renderer;
  const int columns = std::min<int>(a.columns, static_cast<int>(a.count));
  const int rows = static_cast<int>((a.count + columns - 1) / columns);
  const int tw = a.tile_width, th = a.tile_height;
  cv::Mat sheet(rows * 2 * th, columns * tw, CV_8UC3, cv::Scalar(255, 255, 255));
  nlohmann::json cast = nlohmann::json::array();
  for (uint64_t i = 0; i < a.count; ++i) {
    const builtin::Style style = builtin::styleFromSeed(a.first + i);
    std::printf("%s\n", builtin::describe(style).c_str());
    cast.push_back(builtin::styleJson(style));
    if (a.sheet.empty()) continue;
    if (!renderer) renderer.emplace(rig, RenderOptions{.samples = 4, .seed = 1});
    const auto actor = makeBuiltinActor(ActorPlacement{}, style);
    const std::vector<CameraView> views = renderer->render(actor->pose(a.motion, a.time_s), 0);
    const int col = static_cast<int>(i) % columns, row = static_cast<int>(i) / columns;
    for (size_t v = 0; v < views.size(); ++v) {
      const Image& img = views[v].color;
      cv::Mat rgb(img.height, img.width, CV_8UC3, const_cast<uint8_t*>(img.data.data()));
      cv::Mat bgr;
      cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
      bgr.copyTo(sheet(cv::Rect(col * tw, (row * 2 + static_cast<int>(v)) * th, tw, th)));
    }
  }
  if (!a.sheet.empty()) {
    std::vector<uint8_t> png;
    MUGEN_CHECK(cv::imencode(".png", sheet, png, {cv::IMWRITE_PNG_COMPRESSION, 9}), a.sheet,
                "PNG encoding failed");
    writeFileAtomic(a.sheet, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
    std::printf("wrote %s: %d x %d performers, front row over back row\n", a.sheet.c_str(), columns, rows);
  }
  writeReport(a.report, {{"first_seed", a.first}, {"count", a.count}, {"sheet", a.sheet}, {"cast", cast}});
  return 0;
}

}  // namespace

void addCastCommand(CLI::App& app) {
  static CastArgs a;
  auto* cast = app.add_subcommand(
      "cast", "list seeded built-in performers (builtin:seed=N) and render them into a picture sheet");
  cast->add_option("--first", a.first, "first seed")->capture_default_str();
  cast->add_option("--count", a.count, "how many seeds")->capture_default_str();
  cast->add_option("--sheet", a.sheet, "write the picture sheet here (PNG); without it, only list");
  cast->add_option("--motion", a.motion, "motion to pose them in")->capture_default_str();
  cast->add_option("--time", a.time_s, "motion time, seconds")->capture_default_str();
  cast->add_option("--columns", a.columns, "performers per row")->capture_default_str();
  cast->add_option("--tile-width", a.tile_width, "pixels per view")->capture_default_str()->check(CLI::Range(32, 2048));
  cast->add_option("--tile-height", a.tile_height, "pixels per view")->capture_default_str()->check(CLI::Range(32, 2048));
  cast->add_option("--report", a.report, "write the cast (every style's keys) here as JSON");
  cast->callback([] {
    const int rc = runMain("capture", [] { return runCast(a); });
    if (rc) throw CLI::RuntimeError(rc);
  });
}

}  // namespace mugen::studio
