// Front or back on real reconstructions: takes of the built-in actor recorded through the 8-camera
// studio rig, one standing as the others do and one turned about the vertical, reconstructed and
// linked. A person is nearly symmetric under a half turn, so the skeletons match both at the true
// turn and half a turn from it; the link step must choose the true one (from the surfaces) for
// every kept transition between the two takes.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>

#include "core/fileio.h"
#include "core/graph.h"
#include "preprocess/link/link_command.h"
#include "preprocess/reconstruct/pipeline.h"
#include "preprocess/skeleton/skeleton_from_volume.h"
#include "tests/support/test_support.h"

namespace mugen::link {
namespace {

namespace fs = std::filesystem;

std::string captureBin() { return test::binDir() + "/capture/mugen-capture"; }

bool haveStudio() {
  std::string out;
  return fs::exists(captureBin()) && test::runCommand(captureBin() + " record --help 2>&1", &out) == 0 &&
         out.find("--place") != std::string::npos;
}

// Idle: the most nearly symmetric of the built-in motions, so the hardest to tell front from
// back. Half resolution, no antialiasing, 12 frames, the turned takes from a tenth of a second
// later (so that no two frames are the same pose): quick to record and carve.
constexpr int kFrames = 12;

void recordAndReconstruct(const test::TempDir& dir, const std::string& name, double yaw_deg, double start_s) {
  const std::string take = dir.str("takes/" + name);
  std::string out;
  char placing[64];
  std::snprintf(placing, sizeof placing, "0,0,%g --start %g", yaw_deg, start_s);
  ASSERT_EQ(test::runCommand(captureBin() + " record --backend sim --actor builtin --motion idle --frames " +
                                 std::to_string(kFrames) + " --rig " + test::sourceDir() +
                                 "/config/rig-studio8.json --image-scale 0.5 --samples 1 --no-masks --place " +
                                 placing + " --out " + take + " 2>&1",
                             &out),
            0)
      << out;
  reconstruct::ReconstructOptions opt;
  opt.take_dir = take;
  opt.out_path = dir.str("clips/" + name + ".clip");
  opt.voxel_size = 0.01;
  opt.progress = false;
  fs::create_directories(dir.str("clips"));
  reconstruct::reconstructTake(opt, reconstruct::ReconstructConfig{},
                               [](const std::vector<uint8_t>& v, const std::string& where) {
                                 return skeleton::skeletonFromVdbStream(v, skeleton::SkeletonOptions{}, nullptr, where);
                               });
}

double wrapDeg(double d) {
  d = std::fmod(d, 360.0);
  if (d <= -180) d += 360;
  if (d > 180) d -= 360;
  return d;
}

// Links the upright take with the turned one; every transition between them must turn by the
// true angle (A -> B by -turn, B -> A by +turn: the alignment maps the target into the source's
// frame) within 5 degrees, and none lies near the opposite angle.
void expectTrueTurn(const test::TempDir& dir, const std::string& turned, double turn_deg) {
  LinkOptions opt;
  opt.clips = {dir.str("clips/upright.clip"), dir.str("clips/" + turned + ".clip")};
  opt.out = dir.str("graph_" + turned);
  opt.heatmaps = false;
  opt.selection.per_pair = 0;  // every local minimum: as many transitions as the takes allow
  opt.max_wait_s = 0;
  const nlohmann::json report = runLink(opt);
  const MotionGraph g = MotionGraph::load(opt.out + "/graph.json");
  const int upright = g.clipIndex("upright"), other = g.clipIndex(turned);
  ASSERT_GE(upright, 0);
  ASSERT_GE(other, 0);
  int between = 0;
  for (size_t t = 0; t < g.transitions.size(); ++t) {
    const Transition& tr = g.transitions[t];
    if (tr.from_clip == tr.to_clip) continue;
    ++between;
    const double truth = tr.from_clip == upright ? -turn_deg : turn_deg;
    const double yaw = tr.yaw * 180 / std::numbers::pi;
    const nlohmann::json& f = report["facing"]["transitions"][t];
    std::printf("%s %u -> %s %u: yaw %.2f deg (truth %.0f), other basin %.2f deg; skeletons %.4f vs %.4f m, "
                "surfaces %.4f vs %.4f m\n",
                g.clips[tr.from_clip].name.c_str(), tr.from_frame, g.clips[tr.to_clip].name.c_str(), tr.to_frame,
                yaw, truth, f.value("other_yaw_deg", 0.0), f.value("skeleton_cost_m", 0.0),
                f.value("other_skeleton_cost_m", 0.0), f.value("surface_m", 0.0), f.value("other_surface_m", 0.0));
    EXPECT_EQ(f["decided_by"], "surfaces") << "transition " << t;
    EXPECT_LE(std::abs(wrapDeg(yaw - truth)), 5.0) << "transition " << t;
    EXPECT_GT(std::abs(wrapDeg(yaw - truth - 180)), 90.0) << "transition " << t;
  }
  EXPECT_GE(between, 2) << "too few transitions between the takes to tell anything";
}

TEST(FacingStudioIntegration, TurnedTakesLinkAtTheTrueTurnNotHalfARoundFromIt) {
  if (!haveStudio()) GTEST_SKIP() << "no virtual studio recorder with --place in this build: " << captureBin();
  test::TempDir dir;
  recordAndReconstruct(dir, "upright", 0, 0);
  recordAndReconstruct(dir, "quarter", 90, 0.1);
  recordAndReconstruct(dir, "half", 180, 0.1);
  if (HasFatalFailure()) return;
  expectTrueTurn(dir, "quarter", 90);
  expectTrueTurn(dir, "half", 180);
}

}  // namespace
}  // namespace mugen::link
