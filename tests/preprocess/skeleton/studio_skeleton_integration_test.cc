// Skeletons of virtual-studio hulls against the studio's ground truth (issue #7's first bar):
// takes recorded with `mugen-capture record --backend sim`, reconstructed (segment, carve) and
// thinned by the skeleton code exactly as `mugen-preprocess reconstruct` does, then scored with
// bone_truth.h: the human topology (five endpoints: hands, feet, head; one tree), the part count
// from frame to frame and across motions, every skeleton point near a bone, every limb bone
// covered.
//
// The committed tests stay lean (4 cameras, a few frames per motion). MUGEN_SKELETON_STUDIO_DIR
// points the Survey test at a folder laid out as tools/demo.sh leaves it (takes/<name>/ and
// clips/<name>.clip, any number of frames): it scores every clip there, rethinning each frame's
// stored volume with the current code, and prints the figures docs/skeletons.md quotes.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <optional>

#include "core/clip.h"
#include "core/fileio.h"
#include "core/take.h"
#include "preprocess/reconstruct/pipeline.h"
#include "preprocess/skeleton/skeleton_from_volume.h"
#include "tests/preprocess/skeleton/bone_truth.h"
#include "tests/support/test_support.h"

namespace mugen::skeleton {
namespace {

namespace fs = std::filesystem;

std::string captureBin() { return mugen::test::binDir() + "/capture/mugen-capture"; }

bool haveStudio() {
  std::string out;
  return fs::exists(captureBin()) &&
         mugen::test::runCommand(captureBin() + " record --help 2>&1", &out) == 0 &&
         out.find("--actor") != std::string::npos;
}

struct ClipScore {
  std::string name;
  int frames = 0, human = 0;
  std::map<int, int> parts;  // part count -> frames
  int modal_parts = 0, modal_frames = 0;
  int stable_steps = 0;  // consecutive frame pairs with equal part counts
  size_t points = 0, points_near = 0;
  int frames_all_near = 0;  // frames whose every point is within 4 cm of a bone
  double max_distance = 0;
  int frames_covered = 0;  // frames whose every limb bone is >= 80 % covered
  double min_coverage = 1, sum_min_coverage = 0;
  double thin_ms = 0;
};

// With `options` each frame's stored volume is thinned again; without, the clip's stored
// skeleton is scored (what the reconstruction's hook made).
ClipScore scoreClip(const std::string& name, const std::string& clip_path,
                    const std::string& take_dir, const std::optional<SkeletonOptions>& options,
                    bool verbose) {
  ClipScore c;
  c.name = name;
  ClipReader clip(clip_path);
  // Without the take (the pipeline test removes its takes) only the part counts are scored.
  const bool truth = fs::exists(take_dir);
  std::optional<TakeReader> take;
  if (truth) take.emplace(take_dir);
  int last_parts = -1;
  for (uint32_t i = 0; i < clip.frameCount(); ++i) {
    const ClipFrame f = clip.read(i, options.has_value());
    SkeletonStats stats;
    const Skeleton s = f.volume.empty() ? f.skeleton
                                        : skeletonFromVdbStream(f.volume, *options, &stats,
                                                                name + " frame " + std::to_string(i));
    c.thin_ms += stats.thin_ms + stats.graph_ms;
    test::FrameScore fs;
    if (truth) {
      fs = test::scoreSkeleton(
          s, test::truthJoints(readJsonFile(take->groundTruthJointsPath(f.source_frame))));
    } else {
      fs.parts = int(s.parts.size());
      fs.endpoints = s.endpointCount();
      fs.min_coverage = 0;
      fs.why = " no ground truth;";
    }
    ++c.frames;
    c.human += fs.human_topology;
    ++c.parts[fs.parts];
    if (last_parts >= 0) c.stable_steps += fs.parts == last_parts;
    last_parts = fs.parts;
    c.points += fs.points;
    c.points_near += fs.points_near;
    c.frames_all_near += fs.points == fs.points_near;
    c.max_distance = std::max(c.max_distance, fs.max_distance);
    c.frames_covered += fs.min_coverage >= 0.8;
    c.min_coverage = std::min(c.min_coverage, fs.min_coverage);
    c.sum_min_coverage += fs.min_coverage;
    if (verbose && (!fs.human_topology || fs.min_coverage < 0.8 || fs.points != fs.points_near)) {
      std::string cov;
      for (const auto& [bone, frac] : fs.coverage)
        if (frac < 0.8) cov += " " + bone + "=" + std::to_string(int(frac * 100)) + "%";
      std::printf("  %s frame %u: %d parts, %d endpoints, max %.1f cm;%s%s\n", name.c_str(), i,
                  fs.parts, fs.endpoints, fs.max_distance * 100, fs.why.c_str(), cov.c_str());
    }
  }
  for (const auto& [p, n] : c.parts)
    if (n > c.modal_frames) c.modal_parts = p, c.modal_frames = n;
  return c;
}

void print(const ClipScore& c) {
  std::string parts;
  for (const auto& [p, n] : c.parts) parts += " " + std::to_string(p) + ":" + std::to_string(n);
  std::printf(
      "%-14s %3d frames: human %5.1f %%, parts {%s } (modal %d on %5.1f %%, steps equal %5.1f %%), "
      "points within 4 cm %6.2f %% (frames all %5.1f %%, max %.1f cm), limbs >= 80 %% on %5.1f %% "
      "(worst %.0f %%, mean worst %.0f %%), %s\n",
      c.name.c_str(), c.frames, 100.0 * c.human / c.frames, parts.c_str(), c.modal_parts,
      100.0 * c.modal_frames / c.frames,
      c.frames > 1 ? 100.0 * c.stable_steps / (c.frames - 1) : 100.0,
      100.0 * double(c.points_near) / double(std::max<size_t>(1, c.points)),
      100.0 * c.frames_all_near / c.frames, c.max_distance * 100,
      100.0 * c.frames_covered / c.frames, c.min_coverage * 100,
      100.0 * c.sum_min_coverage / c.frames,
      c.thin_ms > 0 ? (std::to_string(int(c.thin_ms / c.frames)) + " ms/frame").c_str()
                    : "stored skeletons");
}

// Records `frames` frame sets of one motion through the 8-camera studio rig (the demo's; four
// cameras leave wedges on the hull that no pruning undoes) and reconstructs them
// (the skeleton hook as `mugen-preprocess reconstruct` sets it).
void recordAndReconstruct(const mugen::test::TempDir& dir, const std::string& name,
                          const std::string& actor_args, int frames, double fps, double voxel) {
  std::string out;
  const std::string take = dir.str("takes/" + name);
  ASSERT_EQ(mugen::test::runCommand(captureBin() + " record --backend sim " + actor_args +
                                        " --frames " + std::to_string(frames) + " --fps " +
                                        std::to_string(fps) + " --rig " +
                                        mugen::test::sourceDir() + "/config/rig-studio8.json" +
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

// The built-in actor's five motions, two frames each (the start and the middle of the motion),
// 8 cameras, 1 cm voxels (the demo's): the human topology and one part count (linking matches
// only equal part counts) over all ten frames; and on the standing motions (idle, walk, wave,
// whose hulls are human-shaped) every skeleton point within 4 cm of a bone and every limb bone
// covered along 80 % of its length. docs/skeletons.md gives the measured numbers for the whole
// bar.
TEST(SkeletonStudioIntegration, BuiltinActorMotionsHaveOneHumanPartStructure) {
  if (!haveStudio()) GTEST_SKIP() << "no virtual studio recorder in this build: " << captureBin();
  mugen::test::TempDir dir;
  // Frame rates that put the second frame at the middle of each motion.
  const std::pair<const char*, double> motions[] = {
      {"idle", 0.5}, {"walk", 2.0}, {"wave", 0.91}, {"jump", 1.25}, {"crouch", 0.67}};
  std::vector<ClipScore> scores;
  for (const auto& [motion, fps] : motions) {
    recordAndReconstruct(dir, motion, std::string("--actor builtin --motion ") + motion, 2, fps,
                         0.01);
    if (HasFatalFailure()) return;
    scores.push_back(scoreClip(motion, dir.str(std::string("clips/") + motion + ".clip"),
                               dir.str(std::string("takes/") + motion), std::nullopt, true));
    print(scores.back());
  }
  int frames = 0, human = 0;
  std::map<int, int> parts;
  for (const auto& c : scores) {
    frames += c.frames;
    human += c.human;
    for (const auto& [p, n] : c.parts) parts[p] += n;
  }
  EXPECT_GE(human, 0.8 * frames) << human << " of " << frames << " frames human";
  EXPECT_GE(parts[6], 0.8 * frames) << "fewer than 80 % of the frames have the six parts";
  for (const auto& c : scores) {
    if (c.name == "jump" || c.name == "crouch") continue;  // see docs/skeletons.md "Measured"
    EXPECT_EQ(c.frames_all_near, c.frames) << c.name << ": a point beyond 4 cm of every bone";
    EXPECT_EQ(c.frames_covered, c.frames) << c.name << ": a limb bone covered below 80 %";
  }
}

// DISABLED: measured 2026-12-15 (8 cameras, 1 cm, 6 frames each): human topology on 0/6 (Walk)
// and 1/6 (Run) frames, part counts 5-18; through the two-tier portrait rig 0/6 and 0/6, part
// counts 4-15. The Soldier's hulls are blobs (arms fused with the
// torso, a box below the feet) from the segmentation against the studio room; the skeleton
// cannot make them human. Enable with --gtest_also_run_disabled_tests once the hulls are.
TEST(SkeletonStudioIntegration, DISABLED_SoldierWalkAndRunHaveTheHumanTopology) {
  MUGEN_REQUIRE_SHARED(soldier, "gltf/Soldier.glb");
  if (!haveStudio()) GTEST_SKIP() << "no virtual studio recorder in this build: " << captureBin();
  mugen::test::TempDir dir;
  std::vector<ClipScore> scores;
  for (const char* motion : {"Walk", "Run"}) {
    recordAndReconstruct(dir, motion,
                         "--actor " + soldier + " --motion " + motion + " --height 1.75", 3, 4.0,
                         0.01);
    if (HasFatalFailure()) return;
    scores.push_back(scoreClip(motion, dir.str(std::string("clips/") + motion + ".clip"),
                               dir.str(std::string("takes/") + motion), std::nullopt, true));
    print(scores.back());
  }
  for (const auto& c : scores) {
    EXPECT_GE(c.human, 0.9 * c.frames) << c.name;
    EXPECT_GE(c.modal_frames, 0.9 * c.frames) << c.name;
    EXPECT_GE(c.frames_covered, 0.9 * c.frames) << c.name;
  }
}

// The survey's options: the defaults, each overridable from the environment (for tuning).
SkeletonOptions surveyOptions() {
  SkeletonOptions o;
  auto env = [](const char* name, double& value) {
    if (const char* v = std::getenv(name)) value = std::atof(v);
  };
  env("MUGEN_SKELETON_OPEN", o.open_radius);
  env("MUGEN_SKELETON_SPUR", o.graph.spur_ratio);
  env("MUGEN_SKELETON_MERGE", o.graph.merge_ratio);
  env("MUGEN_SKELETON_SHORT_LIMB", o.graph.short_limb_ratio);
  env("MUGEN_SKELETON_LOOP", o.graph.loop_ratio);
  env("MUGEN_SKELETON_TIP", o.thin.min_tip_radius_voxels);
  env("MUGEN_SKELETON_CONT_OFFSET", o.graph.continue_offset_ratio);
  env("MUGEN_SKELETON_CONT_EXIT", o.graph.continue_exit_ratio);
  env("MUGEN_SKELETON_CONT_FIT", o.graph.continue_fit_ratio);
  env("MUGEN_SKELETON_CONT_DEPTH", o.graph.continue_depth_ratio);
  if (std::getenv("MUGEN_SKELETON_NO_CONT")) o.graph.continue_limbs = false;
  return o;
}

// Scores every clip of an existing studio folder (see the top of the file); skipped without one.
TEST(SkeletonStudioIntegration, Survey) {
  const char* root = std::getenv("MUGEN_SKELETON_STUDIO_DIR");
  if (!root) GTEST_SKIP() << "set MUGEN_SKELETON_STUDIO_DIR to a folder with takes/ and clips/";
  const bool verbose = std::getenv("MUGEN_SKELETON_VERBOSE") != nullptr;
  std::vector<fs::path> clips;
  for (const auto& e : fs::directory_iterator(fs::path(root) / "clips"))
    if (e.path().extension() == ".clip") clips.push_back(e.path());
  std::sort(clips.begin(), clips.end());
  std::map<int, int> parts;
  int frames = 0, human = 0;
  for (const auto& p : clips) {
    const std::string name = p.stem().string();
    const ClipScore c = scoreClip(name, p.string(), (fs::path(root) / "takes" / name).string(),
                                  surveyOptions(), verbose);
    print(c);
    frames += c.frames;
    human += c.human;
    for (const auto& [k, n] : c.parts) parts[k] += n;
  }
  std::string all;
  for (const auto& [k, n] : parts) all += " " + std::to_string(k) + ":" + std::to_string(n);
  std::printf("all: %d frames, human %.1f %%, parts {%s }\n", frames, 100.0 * human / std::max(1, frames),
              all.c_str());
}

}  // namespace
}  // namespace mugen::skeleton
