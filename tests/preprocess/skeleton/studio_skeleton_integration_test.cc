// Skeletons of virtual-studio hulls against the studio's ground truth: takes recorded with
// `mugen-capture record --backend sim`, reconstructed (segment, carve) and thinned by the
// skeleton code exactly as `mugen-preprocess reconstruct` does, then scored with studio_score.h:
// the human topology (five endpoints: hands, feet, head; one tree), the part count from frame to
// frame and across motions, every skeleton point near a bone, every limb bone covered. The
// surveys over many frames are tests/bench/skeleton_survey_bench.cc.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <optional>

#include "capture/studio/builtin_motions.h"
#include "core/clip.h"
#include "core/mesh.h"
#include "core/fileio.h"
#include "core/take.h"
#include "preprocess/reconstruct/pipeline.h"
#include "preprocess/skeleton/skeleton_from_volume.h"
#include "tests/preprocess/skeleton/studio_score.h"
#include "tests/support/test_support.h"

namespace mugen::skeleton {
namespace {

namespace fs = std::filesystem;
using studio_score::ClipScore;
using studio_score::print;
using studio_score::scoreClip;

std::string captureBin() { return mugen::test::binDir() + "/capture/mugen-capture"; }

bool haveStudio() {
  std::string out;
  return fs::exists(captureBin()) &&
         mugen::test::runCommand(captureBin() + " record --help 2>&1", &out) == 0 &&
         out.find("--actor") != std::string::npos;
}

// Records `frames` frame sets of one motion through the 8-camera studio rig (the demo's; four
// cameras leave wedges on the hull that no pruning undoes) and reconstructs them
// (the skeleton hook as `mugen-preprocess reconstruct` sets it).
void recordAndReconstruct(const mugen::test::TempDir& dir, const std::string& name,
                          const std::string& actor_args, int frames, double fps, double voxel,
                          const std::string& rig = "rig-studio8.json") {
  std::string out;
  const std::string take = dir.str("takes/" + name);
  ASSERT_EQ(mugen::test::runCommand(captureBin() + " record --backend sim " + actor_args +
                                        " --frames " + std::to_string(frames) + " --fps " +
                                        std::to_string(fps) + " --rig " +
                                        mugen::test::sourceDir() + "/config/" + rig +
                                        " --out " + take + " --no-masks --samples 1 2>&1",
                                    &out),
            0)
      << out;
  reconstruct::ReconstructOptions opt;
  opt.take_dir = take;
  opt.out_path = dir.str("clips/" + name + ".clip");
  opt.voxel_size = voxel;
  opt.progress = false;
  fs::create_directories(dir.str("clips"));
  reconstruct::reconstructTake(opt, reconstruct::ReconstructConfig{},
                               [](const std::vector<uint8_t>& v, const std::string& where) {
                                 return skeletonFromVdbStream(v, SkeletonOptions{}, nullptr, where);
                               });
}

// recordAndReconstruct at 1 cm, then the skeletons the reconstruction stored, scored and printed
// (empty after a fatal failure: the caller checks HasFatalFailure()).
ClipScore recordAndScore(const mugen::test::TempDir& dir, const std::string& name,
                         const std::string& actor_args, int frames, double fps,
                         const std::string& rig = "rig-studio8.json") {
  recordAndReconstruct(dir, name, actor_args, frames, fps, 0.01, rig);
  if (::testing::Test::HasFatalFailure()) return {};
  ClipScore c = scoreClip(name, dir.str("clips/" + name + ".clip"), dir.str("takes/" + name),
                          std::nullopt, true);
  print(c);
  return c;
}

// The built-in actor's five motions, two frames each (the start and the middle of the motion),
// 8 cameras, 1 cm voxels (the demo's): the human topology and one part count (linking matches
// only equal part counts) over all ten frames; and on every motion but the crouch (whose deep
// squat folds the thighs into the belly in the hull) every skeleton point within 4 cm of a bone
// and every limb bone covered along 80 % of its length. docs/skeletons.md gives the measured
// numbers for the whole bar.
TEST(SkeletonStudioIntegration, BuiltinActorMotionsHaveOneHumanPartStructure) {
  if (!haveStudio()) GTEST_SKIP() << "no virtual studio recorder in this build: " << captureBin();
  mugen::test::TempDir dir;
  // Frame rates that put the second frame at the middle of each motion.
  const std::pair<const char*, double> motions[] = {
      {"idle", 0.5}, {"walk", 2.0}, {"wave", 0.91}, {"jump", 1.25}, {"crouch", 0.67}};
  std::vector<ClipScore> scores;
  for (const auto& [motion, fps] : motions) {
    scores.push_back(
        recordAndScore(dir, motion, std::string("--actor builtin --motion ") + motion, 2, fps));
    if (HasFatalFailure()) return;
  }
  int frames = 0, human = 0;
  std::map<int, int> parts;
  for (const auto& c : scores) {
    frames += c.frames;
    human += c.human;
    for (const auto& [p, n] : c.parts) parts[p] += n;
  }
  // The 90 % bar (measured 10 of 10).
  EXPECT_GE(human, 0.9 * frames) << human << " of " << frames << " frames human";
  EXPECT_GE(parts[6], 0.9 * frames) << "fewer than 90 % of the frames have the six parts";
  // The deep crouch's hull folds the thighs into the belly; the short-limb rule prunes the fold's
  // spur and keeps the head (without it 8 parts there).
  for (const auto& c : scores) {
    if (c.name == "crouch") {
      EXPECT_EQ(c.human, c.frames) << "crouch: a frame is not human";
    }
  }
  for (const auto& c : scores) {
    if (c.name == "crouch") continue;  // the squat's thighs: docs/skeletons.md, "What is missed"
    EXPECT_EQ(c.frames_all_near, c.frames) << c.name << ": a point beyond 4 cm of every bone";
    EXPECT_EQ(c.frames_covered, c.frames) << c.name << ": a limb bone covered below 80 %";
  }
}

// The three skeleton bars for the built-in actor, through the 12-camera studio
// (config/rig-studio12.json: the 8-camera rig plus four cameras at knee height, without which
// the squat's thighs are one block, see SquattingThighsNeedCamerasAtKneeHeight): six frames
// spread over each of the five motions, 1 cm voxels. On at least 90 % of the 30 frames the
// human topology with the modal part count, every skeleton point within 4 cm of a bone, and
// every limb bone covered along 80 % of its length. The dense surveys (360 frames) measure the
// same: docs/skeletons.md, "Measured on the studio".
TEST(SkeletonStudioIntegration, BuiltinActorMeetsTheBarsThroughTwelveCameras) {
  if (!haveStudio()) GTEST_SKIP() << "no virtual studio recorder in this build: " << captureBin();
  mugen::test::TempDir dir;
  constexpr int kFrames = 6;
  // Frames a sixth of each motion's loop apart, the first a quarter step in.
  int frames = 0, human = 0, modal = 0, near = 0, covered = 0;
  for (const mugen::studio::builtin::Motion& m : mugen::studio::builtin::motions()) {
    const std::string& motion = m.name;
    const double fps = kFrames / m.duration_s;
    char start[32];
    std::snprintf(start, sizeof start, "%.4f", 0.25 / fps);
    const ClipScore c =
        recordAndScore(dir, motion, std::string("--actor builtin --motion ") + motion +
                                        " --start " + start,
                       kFrames, fps, "rig-studio12.json");
    if (HasFatalFailure()) return;
    frames += c.frames;
    human += c.human;
    for (const auto& fs : c.frame_scores) modal += fs.parts == 6;
    near += c.frames_all_near;
    covered += c.frames_covered;
  }
  std::printf("all %d frames: human %d, six parts %d, every point within 4 cm %d, every limb "
              "covered %d\n",
              frames, human, modal, near, covered);
  EXPECT_EQ(frames, 5 * kFrames);
  EXPECT_GE(human, 0.9 * frames) << "human topology";
  EXPECT_GE(modal, 0.9 * frames) << "the six parts";
  EXPECT_GE(near, 0.9 * frames) << "every point within 4 cm of a bone";
  EXPECT_GE(covered, 0.9 * frames) << "every limb bone covered along 80 %";
}

// Walking, an upper arm swung forward or back lies against the chest or the back, and the hull
// fuses them; along the fused stretch the hull is thinner than the free arm is thick, so the
// limb continuation must go on to where its line leaves the volume (a stop where a ball of the
// free arm's radius no longer fits left frame 14's upper arm covered along 53 %, 7.1 cm off).
// These are the dense survey's walk frames 13 and 14 (24 fps). On frame 13 the left upper arm's
// straight piece is shorter than twice the fused body's radius beside it, so the forearm's line
// is tried first, and fails; the upper arm's piece is tried next (continue_retry_proximal;
// without it the upper arm is covered along 62 %, a point 5.6 cm off: docs/skeletons.md,
// "Limb continuation").
TEST(SkeletonStudioIntegration, WalkingArmsFusedWithTheBodyReachTheirShoulders) {
  if (!haveStudio()) GTEST_SKIP() << "no virtual studio recorder in this build: " << captureBin();
  mugen::test::TempDir dir;
  const ClipScore c =
      recordAndScore(dir, "walk", "--actor builtin --motion walk --start 0.541667", 2, 24.0);
  if (HasFatalFailure()) return;
  EXPECT_EQ(c.human, c.frames);
  EXPECT_EQ(c.frames_all_near, c.frames) << "a point beyond 4 cm of every bone";
  EXPECT_EQ(c.frames_covered, c.frames) << "a limb bone covered below 80 %";
  SkeletonOptions without;
  without.graph.continue_retry_proximal = false;
  const ClipScore w =
      scoreClip("walk", dir.str("clips/walk.clip"), dir.str("takes/walk"), without, true);
  EXPECT_GE(c.frames_covered, w.frames_covered) << "the retry covers fewer limbs";
}

// Jumping, both arms swing back; on the dense survey's jump frame 6 (15 fps) the hull's right
// forearm was thinner than the opening's ball all along, so the opening erased it and the arm
// ended at the elbow; restore_limb_fraction put it back. Since the actor's hair is auburn
// (docs/skeletons.md, "Costume colours") the same frame keeps its forearm through the opening
// on its own, and no frame of the dense surveys changes without the restore any more (its
// mechanism is tested on a drawn figure: OpeningPutsBackALimbItErasedWhole). The frame stays
// here as it is: human, and every limb covered.
TEST(SkeletonStudioIntegration, JumpingForearmSwungBackIsKept) {
  if (!haveStudio()) GTEST_SKIP() << "no virtual studio recorder in this build: " << captureBin();
  mugen::test::TempDir dir;
  const ClipScore c =
      recordAndScore(dir, "jump", "--actor builtin --motion jump --start 0.4", 1, 15.0);
  if (HasFatalFailure()) return;
  EXPECT_EQ(c.human, 1);
  EXPECT_EQ(c.frames_covered, 1) << "a limb bone covered below 80 %";
  EXPECT_EQ(c.frames_all_near, 1) << "a point beyond 4 cm of every bone";
}

// In the jump's flight the arms are thrown overhead, and the upper arm's line, extended past the
// shoulder, runs down behind it through the trapezius to the upper back. Followed there, the
// continuation would join the arm to the junction from behind the shoulder blade (8.6 cm off the
// bones on the dense survey's jump frame 11, 15 fps). That end lies within the
// junction's own ball, so the continuation is refused (GraphOptions::continue_min_join_ratio)
// and the arm keeps the thinning's curve over the shoulder (docs/skeletons.md, "Limb continuation").
TEST(SkeletonStudioIntegration, RaisedArmsAreNotHookedBehindTheShoulders) {
  if (!haveStudio()) GTEST_SKIP() << "no virtual studio recorder in this build: " << captureBin();
  mugen::test::TempDir dir;
  const ClipScore c =
      recordAndScore(dir, "jump", "--actor builtin --motion jump --start 0.733333", 1, 15.0);
  if (HasFatalFailure()) return;
  EXPECT_EQ(c.human, 1);
  // Measured 4.0 cm: where the shoulder bar leaves the junction, 5 cm above the rig's chest
  // joint, whose bones to the shoulders rise steeply (docs/skeletons.md, "What is missed").
  EXPECT_LT(c.max_distance, 0.05) << "the arm is hooked behind the shoulder";
  EXPECT_EQ(c.frames_covered, 1) << "a limb bone covered below 80 %";
  SkeletonOptions without;
  without.graph.continue_min_join_ratio = 0;
  const ClipScore w =
      scoreClip("jump", dir.str("clips/jump.clip"), dir.str("takes/jump"), without, true);
  EXPECT_LE(c.max_distance, w.max_distance) << "the rule moves a point farther from the bones";
}

// The crouch's held squat (the dense survey's crouch frame 10, 8 fps): the thighs lie forward
// over the calves, and no camera of the 8-camera rig sees between the knees (the lowest look
// down 23°, and their rays between the knees land on a foot). Its hull joins both legs into one
// block from the hips to the knees, whose curve skeleton runs down the middle: a thigh is left
// uncovered (measured 2.4 %). With four cameras at knee height besides
// (config/rig-studio12.json) the hull has the gap; the thinning then rounds each folded knee off
// across the fold, and the sharpened corner (GraphOptions::sharpen_corners) puts it back: both
// thighs covered along 90.5 % and 94.0 %, 79.8 % each without the sharpening
// (docs/skeletons.md, "Folded joints").
TEST(SkeletonStudioIntegration, SquattingThighsNeedCamerasAtKneeHeight) {
  if (!haveStudio()) GTEST_SKIP() << "no virtual studio recorder in this build: " << captureBin();
  auto thighs = [](const ClipScore& c) {
    EXPECT_EQ(c.frame_scores.size(), 1u);
    if (c.frame_scores.empty()) return std::array<double, 2>{0, 0};
    const auto& cov = c.frame_scores[0].coverage;
    return std::array<double, 2>{cov.at("left_upper_leg"), cov.at("right_upper_leg")};
  };
  std::map<std::string, std::array<double, 2>> covered;
  std::array<double, 2> rounded{};
  for (const std::string rig : {"rig-studio8.json", "rig-studio12.json"}) {
    mugen::test::TempDir dir;
    std::printf("%s:\n", rig.c_str());
    const ClipScore c =
        recordAndScore(dir, "crouch", "--actor builtin --motion crouch --start 1.25", 1, 8.0, rig);
    if (HasFatalFailure()) return;
    EXPECT_EQ(c.human, 1) << rig;
    covered[rig] = thighs(c);
    std::printf("%s: thighs covered along %.1f %% and %.1f %%\n", rig.c_str(),
                100 * covered[rig][0], 100 * covered[rig][1]);
    if (rig == "rig-studio12.json") {
      SkeletonOptions no_corners;
      no_corners.graph.sharpen_corners = false;
      rounded = thighs(scoreClip("crouch", dir.str("clips/crouch.clip"), dir.str("takes/crouch"),
                                 no_corners, false));
    }
  }
  const auto& low = covered["rig-studio12.json"];
  EXPECT_GE(low[0], 0.8) << "left thigh";
  EXPECT_GE(low[1], 0.8) << "right thigh";
  EXPECT_LT(rounded[0] + rounded[1], low[0] + low[1]) << "the sharpened knees cover no more";
  const auto& high = covered["rig-studio8.json"];
  EXPECT_GE(std::min(low[0], low[1]), std::min(high[0], high[1]))
      << "the knee-height cameras cover a thigh less";
}

// A seeded performer in a skirt (seed 20 of the cast, docs/actors.md: long hair, bare legs
// below the hem), standing idle, through rig-studio8 at 1 cm: the hull joins the thighs inside
// the skirt and a hanging arm with the body (measured: four ends, both thighs and the right arm
// covered 0 %), and the frame is flagged fused; the demo actor's frame at the same time is not.
TEST(SkeletonStudioIntegration, SkirtedPerformersFusedFrameIsFlagged) {
  if (!haveStudio()) GTEST_SKIP() << "no virtual studio recorder in this build: " << captureBin();
  mugen::test::TempDir dir;
  for (const std::string actor : {"builtin:seed=20", "builtin"}) {
    const std::string name = actor == "builtin" ? "demo" : "skirt";
    recordAndReconstruct(dir, name, "--actor " + actor + " --motion idle --start 1.0", 1, 1.0,
                         0.01);
    if (HasFatalFailure()) return;
    const ClipScore c = scoreClip(name, dir.str("clips/" + name + ".clip"),
                                  dir.str("takes/" + name), SkeletonOptions{}, true);
    print(c);
    ASSERT_EQ(c.frames, 1);
    if (name == "skirt") {
      EXPECT_LT(c.frame_scores[0].endpoints, 5) << "the frame has the human's five ends";
      EXPECT_EQ(c.fused, 1) << "the skirt's frame is not flagged";
    } else {
      EXPECT_EQ(c.human, 1);
      EXPECT_EQ(c.fused, 0) << "the demo actor's frame is flagged";
    }
  }
}

}  // namespace
}  // namespace mugen::skeleton
