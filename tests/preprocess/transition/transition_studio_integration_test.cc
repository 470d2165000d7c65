// The transition bars on real virtual-studio data: the built-in actor's walk and idle
// motions recorded through the 8-camera studio at half resolution (as the end-to-end test records
// the demo), reconstructed as carved hulls (1 cm voxels) and linked; every transition clip in the
// graph is measured. MUGEN_TRANSITION_GRAPH=<graph folder> measures an existing graph
// instead (e.g. the demo's) without recording anything.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "core/clip.h"
#include "core/fileio.h"
#include "core/error.h"
#include "core/graph.h"
#include "preprocess/link/match.h"
#include "preprocess/transition/interpolate.h"
#include "preprocess/transition/point_grid.h"
#include "tests/support/mesh_metrics.h"
#include "tests/support/test_support.h"

namespace mugen {
namespace {

namespace fs = std::filesystem;
using test::aligned;
using test::meanEdge;

// Mean over a's vertices of the distance to the nearest vertex of b.
double meanVertexDistance(const Mesh& a, const Mesh& b) {
  const transition::PointGrid grid(b.positions, 0.02f);
  double s = 0;
  for (const auto& p : a.positions) {
    float d2 = 0;
    grid.nearest(p, &d2);
    s += std::sqrt(d2);
  }
  return a.positions.empty() ? 0 : s / a.positions.size();
}

// Every transition of the graph measured once for the suite.
struct Measured {
  size_t transitions = 0, frames = 0, open_frames = 0, split_frames = 0, failed_endpoints = 0;
  size_t clips = 0, between_clips = 0;  // clips in the graph; transitions from one clip to another
  double worst_first = 0, worst_last = 0, worst_volume = 0, worst_step = 0, mean_step = 0, orig_change = 0;
  double worst_skeleton_first = 0, worst_skeleton_last = 0;  // mean point distance to the ends' parts
};

// Mean distance between corresponding points of a transition frame's skeleton and the parts it
// was interpolated from (same part and point counts).
double meanPointDistance(const Skeleton& s, const std::vector<std::vector<Eigen::Vector3f>>& parts) {
  MUGEN_CHECK(s.parts.size() == parts.size(), "transition skeleton",
              s.parts.size() << " parts, the pairing has " << parts.size());
  double sum = 0;
  size_t n = 0;
  for (size_t k = 0; k < parts.size(); ++k) {
    MUGEN_CHECK(s.parts[k].points.size() == parts[k].size(), "transition skeleton",
                "part " << k << " has " << s.parts[k].points.size() << " points, the pairing " << parts[k].size());
    for (size_t p = 0; p < parts[k].size(); ++p, ++n) sum += (s.parts[k].points[p] - parts[k][p]).norm();
  }
  return n ? sum / static_cast<double>(n) : 0;
}

class TransitionIntegration : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    fs::path graph_dir;
    if (const char* env = std::getenv("MUGEN_TRANSITION_GRAPH")) {
      graph_dir = env;
    } else {
      // CTest runs each case as its own process: the first to take the lock records, reconstructs
      // and links; the others reuse the graph while the programs are the ones that wrote it.
      const fs::path base = fs::path(test::binDir()) / "transition-integration";
      fs::create_directories(base);
      const int lock = ::open((base / "lock").c_str(), O_CREAT | O_RDWR, 0644);
      ::flock(lock, LOCK_EX);
      std::string key = "walk+idle studio8@0.5/1spp ";  // outputs of other settings are not reused
      for (const char* prog : {"capture/mugen-capture", "preprocess/mugen-preprocess"}) {
        std::error_code ec;
        key += std::to_string(fs::last_write_time(fs::path(test::binDir()) / prog, ec).time_since_epoch().count()) + " ";
      }
      const fs::path marker = base / "done";
      if (!fs::exists(marker) || readFileText(marker.string()) != key) {
        fs::remove(marker);
        // The walk and the idle motion through the 8-camera studio at half resolution. The walk
        // alone links only with itself there, and only between frames of the very same pose
        // (walk(t) = walk(0.5 s - t): frames 5 and 10 at 30 fps), which measures nothing; with the
        // idle motion the graph has transitions between different poses both ways.
        error_ = runStudioPipeline(base / "run", {"walk", "idle"}, 20);
        if (error_.empty()) writeFileAtomic(marker.string(), key);
      }
      ::flock(lock, LOCK_UN);
      ::close(lock);
      if (!error_.empty()) return;
      graph_dir = base / "run" / "graph";
    }
    try {
      m_ = measure(graph_dir);
    } catch (const std::exception& e) {
      error_ = e.what();
    }
  }
  void SetUp() override {
    ASSERT_TRUE(error_.empty()) << error_;
    ASSERT_GT(m_.transitions, 0u) << "the studio clips should link at least with themselves";
  }
  static std::string runStudioPipeline(const fs::path& root, const std::vector<std::string>& motions, int frames);
  static Measured measure(const fs::path& graph_dir);
  static Measured m_;
  static std::string error_;
};
Measured TransitionIntegration::m_;
std::string TransitionIntegration::error_;

// Records `frames` frames of each motion, reconstructs and links them into `root`/graph; returns
// what failed, or "".
std::string TransitionIntegration::runStudioPipeline(const fs::path& root, const std::vector<std::string>& motions,
                                                     int frames) {
  fs::remove_all(root);
  fs::create_directories(root);
  const std::string bin = test::binDir(), src = test::sourceDir();
  std::string clips, log;
  for (const std::string& m : motions) {
    const std::string take = (root / "takes" / m).string(), clip = (root / (m + ".clip")).string();
    if (test::runCommand(bin + "/capture/mugen-capture record --backend sim --actor builtin --motion " + m +
                             " --frames " + std::to_string(frames) + " --rig " + src +
                             "/config/rig-studio8.json --image-scale 0.5 --samples 1 --out " + take,
                         &log) != 0)
      return "record " + m + ": " + log;
    if (test::runCommand(bin + "/preprocess/mugen-preprocess reconstruct " + take + " --out " + clip +
                             " --voxel-size 0.01",
                         &log) != 0)
      return "reconstruct " + m + ": " + log;
    fs::remove_all(take);
    clips += " " + clip;
  }
  if (test::runCommand(bin + "/preprocess/mugen-preprocess link" + clips + " --out " + (root / "graph").string() +
                           " --no-heatmaps --report " + (root / "link.json").string(),
                       &log) != 0)
    return "link: " + log;
  return "";
}

Measured TransitionIntegration::measure(const fs::path& graph_dir) {
  Measured r;
  const MotionGraph g = MotionGraph::load((graph_dir / "graph.json").string());
  std::vector<ClipReader> clips;
  for (const GraphClip& c : g.clips) {
    const fs::path p = fs::path(c.file).is_absolute() ? fs::path(c.file) : graph_dir / c.file;
    clips.emplace_back(p.string());
  }
  // The yardstick for tearing: the original clips' frame-to-frame change of the mean edge length.
  size_t orig_n = 0;
  for (auto& c : clips) {
    double prev = meanEdge(c.read(0).mesh);
    for (uint32_t f = 1; f < c.frameCount(); ++f) {
      const double cur = meanEdge(c.read(f).mesh);
      r.orig_change += std::abs(cur - prev);
      ++orig_n;
      prev = cur;
    }
  }
  MUGEN_CHECK(orig_n > 0 && r.orig_change > 0, graph_dir.string(), "the clips have too few frames to compare");
  r.orig_change /= orig_n;
  size_t steps = 0;
  for (size_t i = 0; i < g.transitions.size(); ++i) {
    const Transition& t = g.transitions[i];
    r.between_clips += t.from_clip != t.to_clip ? 1 : 0;
    // Bar 3 on the real graph: a failed skeleton is never an endpoint.
    if (!clips[t.from_clip].readSkeleton(t.from_frame).valid || !clips[t.to_clip].readSkeleton(t.to_frame).valid)
      ++r.failed_endpoints;
    MUGEN_CHECK(!t.clip_file.empty(), "transition " + std::to_string(i), "has no transition clip");
    const ClipReader tc((graph_dir / t.clip_file).string());
    MUGEN_CHECK(tc.frameCount() == t.length && t.length > 0, "transition " + std::to_string(i),
                tc.frameCount() << " frames in the clip, " << t.length << " in the graph");
    // The skeletons against the parts they were interpolated from (as the builder pairs them).
    link::SkeletonMatch match;
    match.matched = true;
    match.yaw = t.yaw;
    match.translation = t.translation;
    const link::ResampledPair rp = link::resamplePair(clips[t.from_clip].readSkeleton(t.from_frame),
                                                      clips[t.to_clip].readSkeleton(t.to_frame), match, 4);
    transition::PartPairs pairs;
    pairs.source = rp.parts_source;
    pairs.target = rp.parts_target;
    transition::orientTargetParts(&pairs);
    const double skel_first = meanPointDistance(tc.readSkeleton(0), pairs.source);
    const double skel_last = meanPointDistance(tc.readSkeleton(tc.frameCount() - 1), pairs.target);
    r.worst_skeleton_first = std::max(r.worst_skeleton_first, skel_first);
    r.worst_skeleton_last = std::max(r.worst_skeleton_last, skel_last);
    const Mesh src = clips[t.from_clip].read(t.from_frame).mesh;
    const Mesh dst = aligned(clips[t.to_clip].read(t.to_frame).mesh, t);
    const double v_mean = 0.5 * (src.signedVolume() + dst.signedVolume());
    double prev = meanEdge(src), t_first = 0, t_last = 0, t_volume = 0, t_step = 0;
    int t_step_at = -1;
    for (uint32_t k = 0; k <= tc.frameCount(); ++k) {
      // k == frameCount: the step from the last in-between frame onto the target frame.
      const Mesh m = k < tc.frameCount() ? tc.read(k).mesh : dst;
      if (k < tc.frameCount()) {
        r.open_frames += m.isClosed() ? 0 : 1;
        r.split_frames += m.connectedComponents() == 1 ? 0 : 1;
        t_volume = std::max(t_volume, std::abs(m.signedVolume() / v_mean - 1));
        ++r.frames;
      }
      const double cur = meanEdge(m), step = std::abs(cur - prev) / r.orig_change;
      if (step > t_step) t_step = step, t_step_at = static_cast<int>(k);
      r.mean_step += step;
      ++steps;
      prev = cur;
      if (k == 0) t_first = meanVertexDistance(m, src);
      if (k + 1 == tc.frameCount()) t_last = meanVertexDistance(m, dst);
    }
    std::printf("  t_%04zu %s %u -> %s %u: first %.2f mm, last %.2f mm, volume %.1f %%, edge step %.2f x (into frame %d), "
                "skeleton first %.1f mm, last %.1f mm\n",
                i, g.clips[t.from_clip].name.c_str(), t.from_frame, g.clips[t.to_clip].name.c_str(), t.to_frame,
                t_first * 1000, t_last * 1000, t_volume * 100, t_step, t_step_at, skel_first * 1000, skel_last * 1000);
    r.worst_first = std::max(r.worst_first, t_first);
    r.worst_last = std::max(r.worst_last, t_last);
    r.worst_volume = std::max(r.worst_volume, t_volume);
    r.worst_step = std::max(r.worst_step, t_step);
  }
  r.transitions = g.transitions.size();
  r.clips = g.clips.size();
  r.mean_step /= std::max<size_t>(steps, 1);
  std::printf("%zu transitions, %zu frames: first frame to source %.2f mm, last frame to target %.2f mm (worst); "
              "volume off by %.1f %% (worst); mean edge-length change per step %.2f x the clips' (worst), "
              "%.2f x (mean); clips' change %.4f mm per frame\n",
              r.transitions, r.frames, r.worst_first * 1000, r.worst_last * 1000, r.worst_volume * 100, r.worst_step,
              r.mean_step, r.orig_change * 1000);
  return r;
}

// The suite's graph measures transitions between different poses only while both of its clips
// stay in it: pruned to its largest strongly connected component it can shrink to one clip
// joined to itself (with the built-in actor's trousers dark navy instead of dark denim it kept
// one idle -> idle transition of 22 found), and every bar above then holds on almost nothing.
TEST_F(TransitionIntegration, TheSuitesGraphKeepsBothClipsJoinedToEachOther) {
  if (std::getenv("MUGEN_TRANSITION_GRAPH")) GTEST_SKIP() << "a graph from MUGEN_TRANSITION_GRAPH";
  EXPECT_EQ(m_.clips, 2u) << "walk or idle was pruned from the graph";
  EXPECT_GE(m_.between_clips, 2u) << "of " << m_.transitions << " transitions";
}

TEST_F(TransitionIntegration, NoFailedSkeletonIsAnEndpoint) { EXPECT_EQ(m_.failed_endpoints, 0u); }

TEST_F(TransitionIntegration, EveryFrameIsClosedAndWhole) {
  EXPECT_EQ(m_.open_frames, 0u) << "of " << m_.frames;
  EXPECT_EQ(m_.split_frames, 0u) << "of " << m_.frames;
}

TEST_F(TransitionIntegration, FirstAndLastFramesLieWithin5mmOfTheirEnds) {
  EXPECT_LE(m_.worst_first, 0.005);
  EXPECT_LE(m_.worst_last, 0.005);
}

TEST_F(TransitionIntegration, VolumeStaysWithin10PercentOfTheEndsMean) { EXPECT_LE(m_.worst_volume, 0.10); }

// The written skeletons start at the source's parts and end at the target's (mean over the
// points; kept joined in the source's tree to the end they missed by 13-19 cm where the two trees
// differ, docs/transitions.md).
TEST_F(TransitionIntegration, SkeletonsStartAtTheSourceAndEndAtTheTarget) {
  EXPECT_LE(m_.worst_skeleton_first, 0.03);
  EXPECT_LE(m_.worst_skeleton_last, 0.03);
}

// No tearing: the worst step of the mean edge length is at most 3x the clips' frame-to-frame
// change (docs/transitions.md has the measured figures).
TEST_F(TransitionIntegration, MeanEdgeLengthChangesAtMost3xTheClipsPerStep) { EXPECT_LE(m_.worst_step, 3.0); }

}  // namespace
}  // namespace mugen
