// The whole pipeline on the built-in virtual studio, once for the suite: tools/demo.sh (what
// `make demo` runs) records the built-in actor's five motions (50 frames each), reconstructs,
// links (with transition clips) and plays headless. The tests then check the bars of linking,
// transition clips and the runtime on what it wrote.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/clip.h"
#include "core/fileio.h"
#include "core/graph.h"
#include "core/graph_paths.h"
#include "runtime/player/player.h"
#include "tests/support/mesh_metrics.h"
#include "tests/support/test_support.h"

namespace mugen {
namespace {

namespace fs = std::filesystem;
using test::aligned;
using test::meanEdge;

// CTest runs every test case as its own process, so the pipeline's output is kept in the build
// tree and shared: the first case to get the lock runs tools/demo.sh, the others reuse what it
// wrote as long as the programs have not been rebuilt since (their modification times are the
// key). The takes (raw frames, the bulk of it) are removed once the clips exist.
class PipelineIntegration : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const fs::path root = fs::path(test::binDir()) / "pipeline-integration";
    fs::create_directories(root);
    const int lock = ::open((root / "lock").c_str(), O_CREAT | O_RDWR, 0644);
    ::flock(lock, LOCK_EX);
    std::string key;
    for (const char* prog : {"capture/mugen-capture", "preprocess/mugen-preprocess", "runtime/mugen-runtime"}) {
      std::error_code ec;
      const auto t = fs::last_write_time(fs::path(test::binDir()) / prog, ec);
      key += std::to_string(t.time_since_epoch().count()) + " ";
    }
    key += "studio8@0.5/1spp/50f ";  // the settings below: outputs of other settings are not reused
    const fs::path marker = root / "done";
    std::string done;
    if (fs::exists(marker)) done = readFileText(marker.string());
    if (done.rfind(key, 0) == 0) {
      rc_ = std::stoi(done.substr(key.size()));
      log_ = fs::exists(root / "log.txt") ? readFileText((root / "log.txt").string()) : "";
    } else {
      fs::remove_all(root / "demo");
      const std::string cfg = (root / "runtime.json").string();
      std::ofstream(cfg) << R"({"display": {"eye_width": 320, "eye_height": 360, "hz": 30},
        "player": {"mode": "random", "start_clip": "idle", "seed": 5},
        "script": [{"at_s": 3.0, "clip": "wave"}]})";
      // The demo's 8-camera studio at half resolution without antialiasing: its
      // hulls thin to consistent skeletons, which the 4-camera studio's did not, and it records
      // in about half the time the 4-camera studio at full resolution with 4x MSAA took (that
      // pays for the transition clips of a graph that now links every clip). One transition per
      // clip pair keeps those clips (the bulk of linking) few. 50 frames per take (the demo
      // records each motion whole) keep the run at about 3 minutes.
      // No visitor's stretch: on these short half-resolution takes the hull fuses the arms with
      // the body in every pose, so no skeleton shows a right arm to touch (tests/runtime/touch
      // scripts touches on a synthetic performer).
      const std::string cmd = "cd " + test::sourceDir() + " && MUGEN_DEMO_FRAMES=50 MUGEN_DEMO_RIG=config/rig-studio8.json " +
                              "MUGEN_DEMO_TOUCH_FRAMES=0 " +
                              "MUGEN_DEMO_IMAGE_SCALE=0.5 MUGEN_DEMO_RECORD_ARGS='--samples 1' " +
                              "MUGEN_DEMO_LINK_ARGS='--transitions-per-pair 1' " +
                              "MUGEN_DEMO_PLAY_FRAMES=300 MUGEN_DEMO_RUNTIME_CONFIG=" + cfg + " " +
                              "tools/demo.sh " + test::binDir() + " " + (root / "demo").string();
      log_.clear();
      rc_ = test::runCommand(cmd, &log_);
      fs::remove_all(root / "demo" / "takes");
      std::ofstream(root / "log.txt") << log_;
      std::ofstream(marker) << key << rc_;
    }
    ::flock(lock, LOCK_UN);
    ::close(lock);
    root_ = root.string();
  }
  void SetUp() override { ASSERT_EQ(rc_, 0) << "the pipeline failed:\n" << log_; }
  static std::string out(const std::string& rel) { return root_ + "/demo/" + rel; }

  static std::string root_;
  static int rc_;
  static std::string log_;
};
std::string PipelineIntegration::root_;
int PipelineIntegration::rc_ = -1;
std::string PipelineIntegration::log_;

// The pipeline bar: on the 8-camera studio the linked graph keeps all five clips strongly
// connected with enough transitionable frames (docs/linking.md has the measured figures).
TEST_F(PipelineIntegration, GraphIsStronglyConnectedWithEnoughTransitionableFrames) {
  const auto report = readJsonFile(out("reports/link.json"));
  EXPECT_TRUE(report["graph"]["strongly_connected"].get<bool>());
  EXPECT_EQ(report["graph"]["clips"], 5);
  const double pct = report["transitionable"]["mean_percent"].get<double>();
  std::printf("transitionable frames, mean over ordered pairs of different clips: %.1f %%\n", pct);
  EXPECT_GE(pct, 24.0);
  EXPECT_TRUE(fs::exists(out("graph/transitionable.md")));
}

// Mean over a's vertices of the distance to the nearest vertex of b (brute force on a sample).
double meanVertexDistance(const Mesh& a, const Mesh& b) {
  double s = 0;
  size_t n = 0;
  for (size_t i = 0; i < a.positions.size(); i += 7, ++n) {
    float best = 1e9f;
    for (const auto& q : b.positions) best = std::min(best, (a.positions[i] - q).squaredNorm());
    s += std::sqrt(best);
  }
  return s / std::max<size_t>(n, 1);
}

// The transition bars on the demo's graph (tests/preprocess/transition measures the
// same on a smaller studio graph of its own; docs/transitions.md).
struct TransitionFigures {
  size_t transitions = 0, open_frames = 0, split_frames = 0;
  double worst_first = 0, worst_last = 0, worst_volume = 0, worst_edge_ratio = 0;
};

TransitionFigures measureTransitions(const std::string& graph_dir) {
  TransitionFigures r;
  const MotionGraph g = MotionGraph::load(graph_dir + "/graph.json");
  std::vector<ClipReader> clips;
  for (const GraphClip& c : g.clips) clips.emplace_back(graph_dir + "/" + c.file);
  // The original clips' frame-to-frame edge-length change, the yardstick for tearing.
  double orig_change = 0;
  size_t orig_n = 0;
  for (auto& c : clips)
    for (uint32_t f = 1; f < c.frameCount(); f += 5) {
      orig_change += std::abs(meanEdge(c.read(f).mesh) - meanEdge(c.read(f - 1).mesh));
      ++orig_n;
    }
  orig_change /= std::max<size_t>(orig_n, 1);
  for (size_t i = 0; i < g.transitions.size(); ++i) {
    const Transition& t = g.transitions[i];
    if (t.clip_file.empty()) continue;
    const ClipReader tc(graph_dir + "/" + t.clip_file);
    const Mesh src = clips[t.from_clip].read(t.from_frame).mesh;
    const Mesh dst = aligned(clips[t.to_clip].read(t.to_frame).mesh, t);
    const double v_mean = 0.5 * (src.signedVolume() + dst.signedVolume());
    Mesh prev = src;
    for (uint32_t k = 0; k < tc.frameCount(); ++k) {
      const Mesh m = tc.read(k).mesh;
      r.open_frames += m.isClosed() ? 0 : 1;
      r.split_frames += m.connectedComponents() == 1 ? 0 : 1;
      r.worst_volume = std::max(r.worst_volume, std::abs(m.signedVolume() / v_mean - 1));
      r.worst_edge_ratio = std::max(r.worst_edge_ratio, std::abs(meanEdge(m) - meanEdge(prev)) / orig_change);
      if (k == 0) r.worst_first = std::max(r.worst_first, meanVertexDistance(m, src));
      if (k + 1 == tc.frameCount()) r.worst_last = std::max(r.worst_last, meanVertexDistance(m, dst));
      prev = m;
    }
    ++r.transitions;
  }
  std::printf("%zu transitions: first frame to source %.1f mm, last frame to target %.1f mm (worst), "
              "volume off by %.1f %% (worst), edge-length change %.2f x the clips' (worst)\n",
              r.transitions, r.worst_first * 1000, r.worst_last * 1000, r.worst_volume * 100, r.worst_edge_ratio);
  return r;
}

TEST_F(PipelineIntegration, EveryTransitionClipIsClosedWholeAndJoinsItsEnds) {
  const MotionGraph g = MotionGraph::load(out("graph/graph.json"));
  ASSERT_FALSE(g.transitions.empty());
  for (const Transition& t : g.transitions) {
    ASSERT_FALSE(t.clip_file.empty());
    ASSERT_EQ(ClipReader(out("graph/" + t.clip_file)).frameCount(), t.length);
  }
  const TransitionFigures f = measureTransitions(out("graph"));
  EXPECT_EQ(f.open_frames, 0u);
  EXPECT_EQ(f.split_frames, 0u);
  EXPECT_LE(f.worst_first, 0.005);
  EXPECT_LE(f.worst_last, 0.005);
  EXPECT_LE(f.worst_volume, 0.10);
  // No tearing: the mean edge length changes from frame to frame by at most 3x what the clips'
  // does; the even schedule of refinement and the chosen switch keep it there (docs/transitions.md).
  EXPECT_LE(f.worst_edge_ratio, 3.0);
}

TEST_F(PipelineIntegration, HeadlessPlaybackShowsTheAvatar) {
  int frames = 0;
  for (const auto& e : fs::directory_iterator(out("playback/frames"))) {
    const cv::Mat img = cv::imread(e.path().string());
    ASSERT_FALSE(img.empty());
    // Side by side: each eye shows the performer (bright, non-background pixels) in its middle.
    for (int eye = 0; eye < 2; ++eye) {
      const cv::Mat half = img(cv::Rect(eye * img.cols / 2, 0, img.cols / 2, img.rows));
      const cv::Mat centre = half(cv::Rect(half.cols / 3, half.rows / 5, half.cols / 3, half.rows * 3 / 5));
      // The performer's clothes are coloured; the floor and the backdrop are grey.
      std::vector<cv::Mat> ch;
      cv::split(centre, ch);
      cv::Mat hi = cv::max(cv::max(ch[0], ch[1]), ch[2]), lo = cv::min(cv::min(ch[0], ch[1]), ch[2]);
      const int coloured = cv::countNonZero((hi - lo) > 40);
      EXPECT_GT(coloured, static_cast<int>(centre.total() / 100)) << e.path() << " eye " << eye;
    }
    ++frames;
  }
  EXPECT_EQ(frames, 10);  // 300 frames, every 30th written
  const auto report = readJsonFile(out("reports/runtime.json"));
  EXPECT_EQ(report["display_frames"], 300);
}

TEST_F(PipelineIntegration, InteractiveWaitsMatchTheGraphOnTheRealGraph) {
  const MotionGraph g = MotionGraph::load(out("graph/graph.json"));
  for (int target = 0; target < static_cast<int>(g.clips.size()); ++target) {
    runtime::PlayerOptions opt;
    opt.mode = runtime::PlayMode::kInteractive;
    opt.start_clip = g.clips.front().name;
    runtime::Player p(g, opt);
    for (int i = 0; i < 17 * (target + 1); ++i) p.advance();
    while (p.current().clip < 0) p.advance();
    const int32_t expected = p.paths().wait[p.current().clip][p.current().frame][target];
    ASSERT_GE(expected, 0);
    EXPECT_EQ(p.request(target), expected);
    const uint64_t start = p.step();
    while (p.current().clip != target) p.advance();
    EXPECT_EQ(static_cast<int32_t>(p.step() - start), expected) << g.clips[target].name;
  }
}

}  // namespace
}  // namespace mugen
