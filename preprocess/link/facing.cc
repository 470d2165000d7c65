#include "preprocess/link/facing.h"

#include <tbb/parallel_for.h>

#include <cmath>
#include <filesystem>
#include <memory>
#include <numbers>

#include "core/clip.h"
#include "core/error.h"

namespace fs = std::filesystem;

namespace mugen::link {

namespace {

double round4(double v) { return std::round(v * 1e4) / 1e4; }
double degrees(double rad) { return std::round(rad * 180 / std::numbers::pi * 100) / 100; }

struct Decision {
  HalfTurnBasins basins;
  transition::SurfaceDistance surface[2];
  bool surfaces = false;
  int chosen = 0;  // 0: near, 1: opposite
};

}  // namespace

nlohmann::json resolveHalfTurns(MotionGraph& graph, const std::string& graph_dir,
                                const std::map<std::string, const ClipSkeletons*>& skeletons,
                                const MatchParams& match, const FacingOptions& options) {
  std::vector<std::unique_ptr<ClipReader>> readers(graph.clips.size());
  std::vector<const ClipSkeletons*> skel(graph.clips.size(), nullptr);
  for (size_t c = 0; c < graph.clips.size(); ++c) {
    const auto it = skeletons.find(graph.clips[c].name);
    MUGEN_CHECK(it != skeletons.end(), "link", "internal: no skeletons for clip '" << graph.clips[c].name << "'");
    skel[c] = it->second;
    if (options.use_surfaces) readers[c] = std::make_unique<ClipReader>((fs::path(graph_dir) / graph.clips[c].file).string());
  }
  std::vector<Decision> dec(graph.transitions.size());
  tbb::parallel_for(size_t{0}, graph.transitions.size(), [&](size_t t) {
    const Transition& tr = graph.transitions[t];
    const MatchSkeleton a = prepareForMatch(skel[tr.from_clip]->frames[tr.from_frame], match);
    const MatchSkeleton b = prepareForMatch(skel[tr.to_clip]->frames[tr.to_frame], match);
    Decision& d = dec[t];
    d.basins = matchHalfTurnBasins(a, b, tr.yaw, match);
    if (!d.basins.near.matched) return;
    d.chosen = d.basins.opposite.cost < d.basins.near.cost ? 1 : 0;
    if (!options.use_surfaces) return;
    const Mesh ma = readers[tr.from_clip]->read(tr.from_frame).mesh;
    const Mesh mb = readers[tr.to_clip]->read(tr.to_frame).mesh;
    if (ma.positions.empty() || mb.positions.empty()) return;
    d.surfaces = true;
    const SkeletonMatch* m[2] = {&d.basins.near, &d.basins.opposite};
    for (int k = 0; k < 2; ++k) d.surface[k] = transition::surfaceDistance(ma, mb, m[k]->yaw, m[k]->translation, options.surface);
    d.chosen = d.surface[1].score < d.surface[0].score ? 1 : 0;
  });
  nlohmann::json out = nlohmann::json::array();
  for (size_t t = 0; t < graph.transitions.size(); ++t) {
    Transition& tr = graph.transitions[t];
    const Decision& d = dec[t];
    if (!d.basins.near.matched) {
      out.push_back({{"transition", t}, {"decided_by", "none: the skeletons do not match"}});
      continue;
    }
    const SkeletonMatch& won = d.chosen ? d.basins.opposite : d.basins.near;
    const SkeletonMatch& lost = d.chosen ? d.basins.near : d.basins.opposite;
    tr.yaw = won.yaw;
    tr.translation = Eigen::Vector3d(won.translation.x(), won.translation.y(), 0.0);
    nlohmann::json j = {{"transition", t},
                        {"yaw_deg", degrees(won.yaw)},
                        {"other_yaw_deg", degrees(lost.yaw)},
                        {"skeleton_cost_m", round4(won.meanCost())},
                        {"other_skeleton_cost_m", round4(lost.meanCost())},
                        {"decided_by", d.surfaces ? "surfaces" : "skeletons"}};
    if (d.surfaces) {
      const auto& sw = d.surface[d.chosen];
      const auto& sl = d.surface[1 - d.chosen];
      j["surface_m"] = round4(sw.score);
      j["other_surface_m"] = round4(sl.score);
      j["surface_geometry_m"] = round4(sw.geometry_m);
      j["other_surface_geometry_m"] = round4(sl.geometry_m);
      j["surface_chroma"] = round4(sw.chroma);
      j["other_surface_chroma"] = round4(sl.chroma);
      j["margin_m"] = round4(sl.score - sw.score);
      j["margin_ratio"] = std::round((sw.score > 0 ? sl.score / sw.score - 1 : 0) * 1000) / 1000;
    } else {
      j["margin_m"] = round4(lost.meanCost() - won.meanCost());
    }
    out.push_back(j);
  }
  return out;
}

}  // namespace mugen::link
