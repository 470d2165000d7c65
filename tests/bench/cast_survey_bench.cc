// The cast survey: scores seeded built-in performers recorded and reconstructed as
// tools/cast_survey.sh leaves them (OUT/seed_N/: style.json, takes/<motion>/ with the studio's
// ground truth, clips/<motion>.clip, masks/<motion>/ the silhouettes reconstruction cut,
// reports/link.json when the clips were linked). One benchmark per performer; its counters are
// the figures docs/skeletons.md and docs/reconstruction.md quote, and a Markdown table of every
// performer is printed at the end:
//   - silhouette IoU of the segmentation against the ground-truth masks: mean, worst view;
//   - ground truth to hull over the true surface some camera sees: mean, mm;
//   - frames with the human topology (5 endpoints), skeleton points within 4 cm of a true bone,
//     the median over frames of the farthest point from every bone;
//   - the transitionable share after linking (the link report's mean over clip pairs).
//
//   MUGEN_CAST_DIR=OUT build/tests/bench/cast_survey_bench
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "core/clip.h"
#include "core/fileio.h"
#include "core/take.h"
#include "tests/capture/studio/silhouette.h"
#include "tests/preprocess/reconstruct/surface_distance.h"
#include "tests/preprocess/reconstruct/truth_views.h"
#include "tests/preprocess/skeleton/studio_score.h"

namespace {

namespace fs = std::filesystem;
namespace ss = mugen::skeleton::studio_score;
using mugen::ClipReader;
using mugen::TakeReader;

struct Performer {
  int seed = 0;
  std::string style;  // describe() line from the listing
  bool fused = false;  // a skirt or a long coat: left out of the topology bar
  int frames = 0, human = 0, views = 0;
  double iou_sum = 0, iou_worst = 1;
  std::string iou_worst_where;
  double truth_sum = 0;  // ground truth -> hull over the seen surface, metres
  size_t truth_samples = 0;
  size_t points = 0, points_near = 0;
  std::vector<double> worst_point;  // per frame, metres
  double transitionable = -1;       // percent, -1 when not linked
};
std::vector<Performer> results;

cv::Mat binary(const std::string& path) {
  cv::Mat m = cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (m.empty()) {
    std::fprintf(stderr, "cast_survey_bench: cannot read %s\n", path.c_str());
    std::exit(2);
  }
  cv::threshold(m, m, 127, 255, cv::THRESH_BINARY);
  return m;
}

// Silhouettes and surface of one clip frame against its take's ground truth.
void scoreFrame(Performer& p, const std::string& motion, const fs::path& dir, const TakeReader& take,
                const mugen::ClipFrame& f) {
  char frame[32];
  std::snprintf(frame, sizeof frame, "frame_%06u", f.source_frame);
  for (const mugen::Camera& cam : take.rig().cameras) {
    const cv::Mat seg = binary((dir / "masks" / motion / frame / (cam.name + ".png")).string());
    const cv::Mat truth = binary((fs::path(take.dir()) / "ground_truth" / "masks" / cam.name /
                                  (std::string(frame) + ".png")).string());
    const double iou = mugen::test::maskIoU(seg, truth);
    p.iou_sum += iou;
    ++p.views;
    if (iou < p.iou_worst) {
      p.iou_worst = iou;
      p.iou_worst_where = motion + " " + frame + " " + cam.name;
    }
  }
  const mugen::Mesh gt = mugen::readPly(take.groundTruthMeshPath(f.source_frame));
  const mugen::test::NearestSurface hull(f.mesh, 0.02);
  const mugen::test::GroundTruthViews seen(gt, take.rig().cameras);
  for (const auto& q : mugen::test::sampleSurface(gt, 20000))
    if (seen.seen(q)) {
      p.truth_sum += hull.query(q).distance;
      ++p.truth_samples;
    }
}

void surveyPerformer(benchmark::State& state, const fs::path& dir, int seed) {
  Performer p;
  for (auto _ : state) {
    p = Performer{};
    p.seed = seed;
    const nlohmann::json style = mugen::readJsonFile((dir / "style.json").string());
    const nlohmann::json& s = style["cast"].at(0);
    const std::string clothes = s.at("clothes");
    p.fused = clothes == "skirt" || clothes == "coat";
    p.style = clothes + ", hair " + s.at("hair").get<std::string>() + ", skin " +
              s.at("color").at("skin").get<std::string>();
    std::vector<fs::path> clips;
    for (const auto& e : fs::directory_iterator(dir / "clips"))
      if (e.path().extension() == ".clip") clips.push_back(e.path());
    std::sort(clips.begin(), clips.end());
    for (const fs::path& clip_path : clips) {
      const std::string motion = clip_path.stem().string();
      const std::string take_dir = (dir / "takes" / motion).string();
      const TakeReader take(take_dir);
      ClipReader clip(clip_path.string());
      for (uint32_t i = 0; i < clip.frameCount(); ++i) scoreFrame(p, motion, dir, take, clip.read(i));
      const ss::ClipScore c = ss::scoreClip(motion, clip_path.string(), take_dir, std::nullopt, false);
      p.frames += c.frames;
      p.human += c.human;
      p.points += c.points;
      p.points_near += c.points_near;
      for (const auto& fs : c.frame_scores) p.worst_point.push_back(fs.max_distance);
    }
    const fs::path link = dir / "reports" / "link.json";
    if (fs::exists(link)) {
      const nlohmann::json r = mugen::readJsonFile(link.string());
      if (r.contains("transitionable") && r["transitionable"].contains("mean_percent"))
        p.transitionable = r["transitionable"]["mean_percent"].get<double>();
    }
  }
  std::sort(p.worst_point.begin(), p.worst_point.end());
  const double frames = std::max(1, p.frames);
  state.counters["frames"] = p.frames;
  state.counters["iou_mean"] = p.iou_sum / std::max(1, p.views);
  state.counters["iou_worst"] = p.iou_worst;
  state.counters["truth_to_hull_mm"] = 1e3 * p.truth_sum / double(std::max<size_t>(1, p.truth_samples));
  state.counters["human_pct"] = 100.0 * p.human / frames;
  state.counters["near_4cm_pct"] = 100.0 * double(p.points_near) / double(std::max<size_t>(1, p.points));
  state.counters["worst_point_median_cm"] = p.worst_point.empty() ? 0 : 100 * p.worst_point[p.worst_point.size() / 2];
  state.counters["transitionable_pct"] = p.transitionable;
  results.push_back(p);
}

const char* mark(bool ok) { return ok ? "" : " ✗"; }

// The table docs/skeletons.md and docs/reconstruction.md quote; ✗ marks a figure that misses its
// bar (IoU mean 0.97, worst view 0.93; truth to hull 10 mm; human 90 %, skirts and coats apart;
// points within 4 cm 95 %).
void printTable() {
  std::printf("\n| seed | costume | frames | IoU mean | IoU worst view | truth→hull mm | human %% | "
              "within 4 cm %% | worst point median cm | transitionable %% |\n"
              "|---|---|---|---|---|---|---|---|---|---|\n");
  int pass_all = 0;
  for (const Performer& p : results) {
    const double frames = std::max(1, p.frames);
    const double iou = p.iou_sum / std::max(1, p.views);
    const double truth = 1e3 * p.truth_sum / double(std::max<size_t>(1, p.truth_samples));
    const double human = 100.0 * p.human / frames;
    const double near = 100.0 * double(p.points_near) / double(std::max<size_t>(1, p.points));
    const bool ok = iou >= 0.97 && p.iou_worst >= 0.93 && truth <= 10 && (p.fused || human >= 90) && near >= 95;
    pass_all += ok;
    char linked[32] = "–";
    if (p.transitionable >= 0) std::snprintf(linked, sizeof linked, "%.1f", p.transitionable);
    std::printf("| %d | %s%s | %d | %.3f%s | %.3f%s | %.1f%s | %.0f%s | %.1f%s | %.1f | %s |\n", p.seed,
                p.style.c_str(), p.fused ? " (no topology bar)" : "", p.frames, iou, mark(iou >= 0.97),
                p.iou_worst, mark(p.iou_worst >= 0.93), truth, mark(truth <= 10), human,
                mark(p.fused || human >= 90), near, mark(near >= 95),
                p.worst_point.empty() ? 0.0 : 100 * p.worst_point[p.worst_point.size() / 2], linked);
  }
  std::printf("\n%d of %zu performers meet every bar\n", pass_all, results.size());
  for (const Performer& p : results)
    std::printf("seed %d worst view: %s (%.3f)\n", p.seed, p.iou_worst_where.c_str(), p.iou_worst);
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  const char* root = std::getenv("MUGEN_CAST_DIR");
  if (!root) {
    std::fprintf(stderr, "cast_survey_bench: set MUGEN_CAST_DIR to the folder tools/cast_survey.sh "
                         "wrote (seed_N/ per performer)\n");
    return 2;
  }
  std::vector<std::pair<int, fs::path>> performers;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(root, ec)) {
    const std::string name = e.path().filename().string();
    if (e.is_directory() && name.rfind("seed_", 0) == 0 && fs::exists(e.path() / "clips"))
      performers.emplace_back(std::atoi(name.c_str() + 5), e.path());
  }
  if (ec || performers.empty()) {
    std::fprintf(stderr, "cast_survey_bench: %s: no seed_N/ folders with clips\n", root);
    return 2;
  }
  std::sort(performers.begin(), performers.end());
  for (const auto& [seed, dir] : performers)
    benchmark::RegisterBenchmark(("cast/seed_" + std::to_string(seed)).c_str(), surveyPerformer, dir, seed)
        ->Iterations(1)
        ->Unit(benchmark::kMillisecond);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  printTable();
  return 0;
}
