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
  bool by_consensus = false;
  bool inconsistent = false;  // neither basin near the clip pair's facing: dropped
};

double wrap(double a) { return std::remainder(a, 2 * std::numbers::pi); }

// A transition agrees with its clip pair's facing within this; the real turns of the demo's
// transitions are under 10 degrees.
constexpr double kAgree = 30 * std::numbers::pi / 180;

double margin(const Decision& d) {
  if (d.surfaces) return std::abs(d.surface[1].score - d.surface[0].score);
  return std::abs(d.basins.opposite.meanCost() - d.basins.near.meanCost());
}

// One clip pair's transitions, both ways, vote on how the two takes face each other: each its
// chosen yaw (B -> A counted as the turn back), weighted by its margin. A transition whose choice
// is more than a quarter turn from the weighted mean while its other basin is within a quarter
// turn of it takes the other basin (one more than 30 degrees off, the other within); one with
// neither basin within 30 degrees is marked inconsistent (the caller drops it): the poses of one frame pair can happen to fit better half a
// turn round, the takes' facing cannot change from frame pair to frame pair.
void applyConsensus(const MotionGraph& graph, std::vector<Decision>& dec) {
  std::map<std::pair<int, int>, std::vector<size_t>> groups;
  for (size_t t = 0; t < graph.transitions.size(); ++t) {
    if (!dec[t].basins.near.matched) continue;
    const Transition& tr = graph.transitions[t];
    groups[{std::min(tr.from_clip, tr.to_clip), std::max(tr.from_clip, tr.to_clip)}].push_back(t);
  }
  for (const auto& [pair, members] : groups) {
    if (members.size() < 2) continue;
    const auto relative = [&](size_t t, int basin) {
      const SkeletonMatch& m = basin ? dec[t].basins.opposite : dec[t].basins.near;
      return graph.transitions[t].from_clip == pair.first ? m.yaw : -m.yaw;
    };
    double cx = 0, cy = 0;
    for (size_t t : members) {
      const double r = relative(t, dec[t].chosen), w = margin(dec[t]);
      cx += w * std::cos(r);
      cy += w * std::sin(r);
    }
    if (std::hypot(cx, cy) <= 0) continue;
    const double consensus = std::atan2(cy, cx);
    for (size_t t : members) {
      Decision& d = dec[t];
      const double chosen = std::abs(wrap(relative(t, d.chosen) - consensus));
      const double other = std::abs(wrap(relative(t, 1 - d.chosen) - consensus));
      if (chosen > kAgree && other <= kAgree) {
        d.chosen = 1 - d.chosen;
        d.by_consensus = true;
      } else if (chosen > kAgree) {
        d.inconsistent = true;
      }
    }
  }
}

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
  applyConsensus(graph, dec);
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
                        {"from", graph.clips[tr.from_clip].name + " " + std::to_string(tr.from_frame)},
                        {"to", graph.clips[tr.to_clip].name + " " + std::to_string(tr.to_frame)},
                        {"decided_by", d.by_consensus ? "clip pair" : d.surfaces ? "surfaces" : "skeletons"}};
    if (d.inconsistent) j["dropped"] = "no basin within 30 degrees of the clip pair's facing";
    if (d.surfaces) {
      const auto& sw = d.surface[d.chosen];
      const auto& sl = d.surface[1 - d.chosen];
      j["surface_m"] = round4(sw.score);
      j["other_surface_m"] = round4(sl.score);
      j["surface_geometry_m"] = round4(sw.geometry_m);
      j["other_surface_geometry_m"] = round4(sl.geometry_m);
      j["surface_chroma"] = round4(sw.chroma);
      j["other_surface_chroma"] = round4(sl.chroma);
      j["margin_m"] = round4(sl.score - sw.score);  // negative where the clip pair overruled
      j["margin_ratio"] = std::round((sw.score > 0 ? sl.score / sw.score - 1 : 0) * 1000) / 1000;
    } else {
      j["margin_m"] = round4(lost.meanCost() - won.meanCost());
    }
    out.push_back(j);
  }
  return out;
}

}  // namespace mugen::link
