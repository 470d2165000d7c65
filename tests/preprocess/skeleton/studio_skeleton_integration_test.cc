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

// The solid a closed mesh bounds, at `voxel` metres: along each column of voxel centres, the
// winding number of the triangles beyond a point (a triangle facing along the column counts +1,
// one facing against it -1) is positive inside. Unlike the parity of crossings this stays right
// where the closed shells of a multi-piece model (armour over a body) overlap; columns along the
// three axes vote (two of three), so that a column through one of a model's small holes does not
// streak.
VoxelVolume truthSolid(const Mesh& mesh, double voxel) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
  for (const auto& p : mesh.positions) {
    lo = lo.cwiseMin(p.cast<double>());
    hi = hi.cwiseMax(p.cast<double>());
  }
  lo = (lo / voxel).array().floor() * voxel - 2 * voxel;  // on the hulls' lattice
  hi += Eigen::Vector3d::Constant(2 * voxel);
  const Eigen::Vector3i n = ((hi - lo) / voxel).array().ceil().cast<int>();
  VoxelVolume v(n.x(), n.y(), n.z(), voxel, lo);
  std::vector<uint8_t> votes(v.size(), 0);
  const double outward = mesh.signedVolume() >= 0 ? 1 : -1;
  const double eps = 1.234e-5;  // off the lattice, so no column runs through an edge
  for (int axis = 0; axis < 3; ++axis) {
    const int ax = (axis + 1) % 3, ay = (axis + 2) % 3;  // the column's cross-section axes
    std::vector<std::vector<std::pair<double, int>>> cross(static_cast<size_t>(n[ax]) * n[ay]);
    for (const Triangle& t : mesh.triangles) {
      const Eigen::Vector3d a = mesh.positions[t[0]].cast<double>(),
                            b = mesh.positions[t[1]].cast<double>(),
                            c = mesh.positions[t[2]].cast<double>();
      const double det = (b[ax] - a[ax]) * (c[ay] - a[ay]) - (c[ax] - a[ax]) * (b[ay] - a[ay]);
      if (std::abs(det) < 1e-16) continue;
      const int along = det * outward > 0 ? 1 : -1;
      const int i0 = std::max(0, int(std::floor((std::min({a[ax], b[ax], c[ax]}) - lo[ax]) / voxel)));
      const int i1 = std::min(n[ax] - 1, int(std::ceil((std::max({a[ax], b[ax], c[ax]}) - lo[ax]) / voxel)));
      const int j0 = std::max(0, int(std::floor((std::min({a[ay], b[ay], c[ay]}) - lo[ay]) / voxel)));
      const int j1 = std::min(n[ay] - 1, int(std::ceil((std::max({a[ay], b[ay], c[ay]}) - lo[ay]) / voxel)));
      for (int j = j0; j <= j1; ++j)
        for (int i = i0; i <= i1; ++i) {
          const double x = lo[ax] + i * voxel + eps, y = lo[ay] + j * voxel + eps;
          const double u = ((x - a[ax]) * (c[ay] - a[ay]) - (c[ax] - a[ax]) * (y - a[ay])) / det;
          const double w = ((b[ax] - a[ax]) * (y - a[ay]) - (x - a[ax]) * (b[ay] - a[ay])) / det;
          if (u < 0 || w < 0 || u + w > 1) continue;
          cross[size_t(j) * n[ax] + i].push_back(
              {a[axis] + u * (b[axis] - a[axis]) + w * (c[axis] - a[axis]), along});
        }
    }
    for (int j = 0; j < n[ay]; ++j)
      for (int i = 0; i < n[ax]; ++i) {
        auto& zs = cross[size_t(j) * n[ax] + i];
        std::sort(zs.begin(), zs.end());
        int winding = 0;  // of the crossings beyond the current voxel
        for (const auto& z : zs) winding += z.second;
        size_t next = 0;
        for (int k = 0; k < n[axis]; ++k) {
          const double zc = lo[axis] + k * voxel;
          while (next < zs.size() && zs[next].first < zc) winding -= zs[next++].second;
          if (winding <= 0) continue;
          int ijk[3];
          ijk[axis] = k, ijk[ax] = i, ijk[ay] = j;
          ++votes[v.index(ijk[0], ijk[1], ijk[2])];
        }
      }
  }
  for (size_t i = 0; i < votes.size(); ++i) v.inside[i] = votes[i] >= 2;
  return v;
}

// How close the ground-truth surface brings an arm to the torso, and one leg to the other:
// vertices are given to their nearest bone; "arm" is the forearm, the hand and the upper arm's
// distal half (the armpit is where arm and torso meet anyway), "leg" the lower leg, the foot and
// the thigh's distal half. Metres, the least vertex distance over both sides.
struct TruthGaps {
  double arm_torso = 1e9, leg_leg = 1e9;
};
TruthGaps truthGaps(const Mesh& mesh, const std::vector<test::TruthJoint>& joints) {
  enum { kOther, kTorso, kArmL, kArmR, kLegL, kLegR };
  std::vector<int> cls(mesh.positions.size(), kOther);
  for (size_t v = 0; v < mesh.positions.size(); ++v) {
    const Eigen::Vector3d p = mesh.positions[v].cast<double>();
    int bone = -1;
    test::nearestBone(joints, p, &bone);
    if (bone < 0) continue;
    const auto& J = joints[bone];
    double t = 0;
    test::pointSegment(p, joints[J.parent].position, J.position, &t);
    const bool distal = J.distal || J.limb_bone == 2 || J.limb_bone == 4 ||
                        ((J.limb_bone == 1 || J.limb_bone == 3) && t > 0.5);
    switch (J.region) {
      case test::Region::kTorso: cls[v] = kTorso; break;
      case test::Region::kLeftArm: cls[v] = distal ? kArmL : kOther; break;
      case test::Region::kRightArm: cls[v] = distal ? kArmR : kOther; break;
      case test::Region::kLeftLeg: cls[v] = distal ? kLegL : kOther; break;
      case test::Region::kRightLeg: cls[v] = distal ? kLegR : kOther; break;
      default: break;
    }
  }
  auto gap = [&](int a, int b) {
    double best = 1e9;
    for (size_t i = 0; i < cls.size(); ++i) {
      if (cls[i] != a) continue;
      for (size_t j = 0; j < cls.size(); ++j)
        if (cls[j] == b) best = std::min(best, double((mesh.positions[i] - mesh.positions[j]).norm()));
    }
    return best;
  };
  TruthGaps g;
  g.arm_torso = std::min(gap(kArmL, kTorso), gap(kArmR, kTorso));
  g.leg_leg = gap(kLegL, kLegR);
  return g;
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
  // MUGEN_SKELETON_TRUTH_SOLID: frames whose ground truth brings an arm (a leg) within one
  // voxel (1 cm) of the torso (the other leg).
  int frames_arm_touching = 0, frames_legs_touching = 0;
  std::vector<test::FrameScore> frame_scores;  // one per frame, in order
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
  // MUGEN_SKELETON_TRUTH_SOLID=VOXEL: the ground-truth mesh's own solid at VOXEL metres is
  // thinned instead of the hull (what the skeleton gives from a perfect volume), and the
  // ground truth's arm-torso and leg-leg gaps are printed per frame.
  const char* solid = std::getenv("MUGEN_SKELETON_TRUTH_SOLID");
  int last_parts = -1;
  for (uint32_t i = 0; i < clip.frameCount(); ++i) {
    const ClipFrame f = clip.read(i, options.has_value());
    SkeletonStats stats;
    const std::string where = name + " frame " + std::to_string(i);
    Skeleton s;
    if (solid && truth && options) {
      const Mesh mesh = readPly(take->groundTruthMeshPath(f.source_frame));
      s = skeletonFromVolume(truthSolid(mesh, std::atof(solid)), *options, &stats, where);
      const TruthGaps g = truthGaps(
          mesh, test::truthJoints(readJsonFile(take->groundTruthJointsPath(f.source_frame))));
      c.frames_arm_touching += g.arm_torso <= 0.01;
      c.frames_legs_touching += g.leg_leg <= 0.01;
      if (verbose)
        std::printf("  %s frame %u: ground truth gaps arm-torso %.1f cm, leg-leg %.1f cm\n",
                    name.c_str(), i, g.arm_torso * 100, g.leg_leg * 100);
    } else {
      s = f.volume.empty() ? f.skeleton : skeletonFromVdbStream(f.volume, *options, &stats, where);
    }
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
    c.frame_scores.push_back(fs);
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
      std::printf("  %s frame %u: %d parts, %d endpoints, max %.1f cm (bone to %s, %.0f %% along "
                  "its part);%s%s\n",
                  name.c_str(), i, fs.parts, fs.endpoints, fs.max_distance * 100,
                  fs.max_bone.c_str(), fs.max_along * 100, fs.why.c_str(), cov.c_str());
    }
  }
  for (const auto& [p, n] : c.parts)
    if (n > c.modal_frames) c.modal_parts = p, c.modal_frames = n;
  return c;
}

void print(const ClipScore& c) {
  std::string parts;
  for (const auto& [p, n] : c.parts) {  // appended piece by piece: GCC 12 warns falsely
    parts += ' ';                         // (-Wrestrict) on " " + std::to_string(p) + ...
    parts += std::to_string(p);
    parts += ':';
    parts += std::to_string(n);
  }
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
  if (std::getenv("MUGEN_SKELETON_TRUTH_SOLID"))
    std::printf("%-14s ground truth within 1 cm: arm-torso on %d, leg-leg on %d of %d frames\n",
                c.name.c_str(), c.frames_arm_touching, c.frames_legs_touching, c.frames);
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
  // The 90 % (10 of 10 since session 7's trousers, docs/skeletons.md "Session 7").
  EXPECT_GE(human, 0.9 * frames) << human << " of " << frames << " frames human";
  EXPECT_GE(parts[6], 0.9 * frames) << "fewer than 90 % of the frames have the six parts";
  // The deep crouch's hull folds the thighs into the belly; the short-limb rule prunes the fold's
  // spur and keeps the head (session 3's rules left 8 parts there).
  for (const auto& c : scores) {
    if (c.name == "crouch") {
      EXPECT_EQ(c.human, c.frames) << "crouch: a frame is not human";
    }
  }
  for (const auto& c : scores) {
    if (c.name == "crouch") continue;  // the squat's folds, see docs/skeletons.md "Measured"
    EXPECT_EQ(c.frames_all_near, c.frames) << c.name << ": a point beyond 4 cm of every bone";
    EXPECT_EQ(c.frames_covered, c.frames) << c.name << ": a limb bone covered below 80 %";
  }
}

// The three bars for the built-in actor, through the 12-camera studio
// (config/rig-studio12.json: the 8-camera rig plus four cameras at knee height, without which
// the squat's thighs are one block, see SquattingThighsNeedCamerasAtKneeHeight): six frames
// spread over each of the five motions, 1 cm voxels. On at least 90 % of the 30 frames the
// human topology with the modal part count, every skeleton point within 4 cm of a bone, and
// every limb bone covered along 80 % of its length. The dense surveys (360 frames) measure the
// same: docs/skeletons.md, "Session 11".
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

// DISABLED: measured 2026-12-15 (8 cameras, 1 cm): human topology on 0/12 (Walk) and 0/12 (Run)
// frames of the dense survey, part counts 1-9; 0/24 from 5 mm hulls too. The Soldier's arm
// armour touches its vest: the ground-truth surface brings an arm within 1 cm of the torso on
// 20/24 frames, so no 1 cm hull separates them, and even the ground truth's own solid thins to
// the human topology on only 8/24 (docs/skeletons.md, "The Soldier"). Enable with
// --gtest_also_run_disabled_tests once the hulls can be.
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

// Walking, an upper arm swung forward or back lies against the chest or the back, and the hull
// fuses them; along the fused stretch the hull is thinner than the free arm is thick, so the
// limb continuation must not stop where a ball of the free arm's radius stops fitting. These are
// the dense survey's walk frames 13 and 14 (24 fps). On frame 14 the old rule (stop where that
// ball stops fitting) left the right upper arm covered along 53 % and a point 7.1 cm from every
// bone. On frame 13 the left upper arm's straight piece is shorter than twice the fused body's
// radius beside it, so the forearm's line was tried, and failed: the upper arm was covered along
// 62 %, a point 5.6 cm off. The upper arm's piece is tried next (continue_retry_proximal), and
// without that the frame misses (docs/skeletons.md, "Session 10").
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
  EXPECT_EQ(w.frames_covered, c.frames - 1)
      << "frame 13's upper arm is covered without the retry: the test no longer tests it";
}

// Jumping, both arms swing back; on the dense survey's jump frame 6 (15 fps) the hull's right
// forearm was thinner than the opening's ball all along, so the opening erased it and the arm
// ended at the elbow (docs/skeletons.md, "Session 9"); restore_limb_fraction put it back. Since
// the actor's hair is auburn (session 11) the same frame keeps its forearm through the opening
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
// shoulder, runs down behind it through the trapezius to the upper back. The limb continuation
// used to follow it there and join the arm to the junction from behind the shoulder blade
// (8.6 cm off the bones on the dense survey's jump frame 11, 15 fps). That end lies within the
// junction's own ball, so the continuation is refused (GraphOptions::continue_min_join_ratio)
// and the arm keeps the thinning's curve over the shoulder (docs/skeletons.md, "Session 11").
TEST(SkeletonStudioIntegration, RaisedArmsAreNotHookedBehindTheShoulders) {
  if (!haveStudio()) GTEST_SKIP() << "no virtual studio recorder in this build: " << captureBin();
  mugen::test::TempDir dir;
  const ClipScore c =
      recordAndScore(dir, "jump", "--actor builtin --motion jump --start 0.733333", 1, 15.0);
  if (HasFatalFailure()) return;
  EXPECT_EQ(c.human, 1);
  // Measured 4.0 cm: where the shoulder bar leaves the junction, 5 cm above the rig's chest
  // joint, whose bones to the shoulders rise steeply (docs/skeletons.md, "Session 10").
  EXPECT_LT(c.max_distance, 0.05) << "the arm is hooked behind the shoulder";
  EXPECT_EQ(c.frames_covered, 1) << "a limb bone covered below 80 %";
  SkeletonOptions without;
  without.graph.continue_min_join_ratio = 0;
  const ClipScore w =
      scoreClip("jump", dir.str("clips/jump.clip"), dir.str("takes/jump"), without, true);
  EXPECT_GT(w.max_distance, 0.06) << "no hook without the rule: the test no longer tests it";
}

// The crouch's held squat (the dense survey's crouch frame 10, 8 fps): the thighs lie forward
// over the calves, and no camera of the 8-camera rig sees between the knees (the lowest look
// down 23°, and their rays between the knees land on a foot). Its hull joins both legs into one
// block from the hips to the knees, whose curve skeleton runs down the middle: a thigh is left
// uncovered (measured 2.4 %). With four cameras at knee height besides
// (config/rig-studio12.json) the hull has the gap; the thinning then rounds each folded knee off
// across the fold, and the sharpened corner (GraphOptions::sharpen_corners) puts it back: both
// thighs covered along 90.5 % and 94.0 %, 79.8 % each without the sharpening
// (docs/skeletons.md, "Session 10").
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
  EXPECT_LT(std::min(high[0], high[1]), 0.2)
      << "a thigh is covered through the 8-camera rig too: the test no longer tests the rig";
}

// The survey's options: the defaults, each overridable from the environment (for tuning).
SkeletonOptions surveyOptions() {
  SkeletonOptions o;
  auto env = [](const char* name, double& value) {
    if (const char* v = std::getenv(name)) value = std::atof(v);
  };
  env("MUGEN_SKELETON_OPEN", o.open_radius);
  env("MUGEN_SKELETON_RESTORE", o.restore_limb_fraction);
  env("MUGEN_SKELETON_WORKING_VOXEL", o.working_voxel);
  env("MUGEN_SKELETON_SPUR", o.graph.spur_ratio);
  env("MUGEN_SKELETON_MERGE", o.graph.merge_ratio);
  env("MUGEN_SKELETON_SHORT_LIMB", o.graph.short_limb_ratio);
  env("MUGEN_SKELETON_LOOP", o.graph.loop_ratio);
  env("MUGEN_SKELETON_TIP", o.thin.min_tip_radius_voxels);
  env("MUGEN_SKELETON_CONT_OFFSET", o.graph.continue_offset_ratio);
  env("MUGEN_SKELETON_CONT_EXIT", o.graph.continue_exit_ratio);
  env("MUGEN_SKELETON_CONT_DEPTH", o.graph.continue_depth_ratio);
  env("MUGEN_SKELETON_CONT_CAP", o.graph.continue_cap_ratio);
  env("MUGEN_SKELETON_CONT_JOIN", o.graph.continue_min_join_ratio);
  if (std::getenv("MUGEN_SKELETON_NO_CONT")) o.graph.continue_limbs = false;
  if (std::getenv("MUGEN_SKELETON_NO_RETRY")) o.graph.continue_retry_proximal = false;
  env("MUGEN_SKELETON_CORNER_TURN", o.graph.corner_min_turn_deg);
  if (std::getenv("MUGEN_SKELETON_NO_SHARPEN")) o.graph.sharpen_corners = false;
  if (std::getenv("MUGEN_SKELETON_FEET_FORK")) o.graph.one_end_per_foot = false;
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
