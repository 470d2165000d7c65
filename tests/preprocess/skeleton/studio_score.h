// Scores the skeletons of a studio clip against the studio's ground truth (bone_truth.h): the
// human topology, part counts and their stability, points near a bone, limb bones covered. Used
// by the studio skeleton tests and by the survey program (tests/bench/skeleton_survey_bench.cc).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/clip.h"
#include "core/fileio.h"
#include "core/mesh.h"
#include "core/take.h"
#include "preprocess/skeleton/skeleton_from_volume.h"
#include "tests/preprocess/skeleton/bone_truth.h"

namespace mugen::skeleton::studio_score {

namespace fs = std::filesystem;

// The solid a closed mesh bounds, at `voxel` metres: along each column of voxel centres, the
// winding number of the triangles beyond a point (a triangle facing along the column counts +1,
// one facing against it -1) is positive inside. Unlike the parity of crossings this stays right
// where the closed shells of a multi-piece model (armour over a body) overlap; columns along the
// three axes vote (two of three), so that a column through one of a model's small holes does not
// streak.
inline VoxelVolume truthSolid(const Mesh& mesh, double voxel) {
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
inline TruthGaps truthGaps(const Mesh& mesh, const std::vector<test::TruthJoint>& joints) {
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
  int fused = 0;  // frames whose skeleton is flagged fused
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
inline ClipScore scoreClip(const std::string& name, const std::string& clip_path,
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
    c.fused += stats.graph.fused;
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
      std::printf("  %s frame %u: %d parts, %d endpoints%s, max %.1f cm (bone to %s, %.0f %% along "
                  "its part);%s%s\n",
                  name.c_str(), i, fs.parts, fs.endpoints, stats.graph.fused ? " (fused)" : "",
                  fs.max_distance * 100,
                  fs.max_bone.c_str(), fs.max_along * 100, fs.why.c_str(), cov.c_str());
    }
  }
  for (const auto& [p, n] : c.parts)
    if (n > c.modal_frames) c.modal_parts = p, c.modal_frames = n;
  return c;
}

inline void print(const ClipScore& c) {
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

}  // namespace mugen::skeleton::studio_score
