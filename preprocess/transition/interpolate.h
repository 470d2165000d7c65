// Transition clips: the in-between frames that join frame f_A of clip A to frame f_B of clip B,
// following the reference method (Hattori, Nakazawa, Takemura):
//   - the skeleton is interpolated by segment vectors (Eq. 7-10): each point is its predecessor
//     plus a blend of the two skeletons' corresponding segment vectors, so segment lengths are
//     kept (plain point-wise blending shrinks a bending arm);
//   - each mesh vertex follows the nearest skeleton point it faces (Eq. 11-12); each skeleton
//     point carries a local frame from its segment direction and its direction of motion along
//     the interpolation (Eq. 14-16, 19-20); corresponding vertices are found in those local
//     frames, their local positions blended (Eq. 17) and taken back to the world through the
//     interpolated frames (Eq. 18);
//   - colours of corresponding vertices are blended.
// Everything is in A's coordinates: B's frame is aligned to A by the linker's translation and
// rotation about +Z before it gets here.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "core/mesh.h"
#include "core/skeleton.h"
#include "preprocess/transition/morph.h"
#include "preprocess/transition/refine.h"

namespace mugen::transition {

// Corresponding parts of the two skeletons, resampled to equal point counts (start to end), the
// target already aligned into the source's coordinates. `source_start_node[k]` /
// `source_end_node[k]` are the source skeleton's node ids at part k's ends (so that parts that
// meet at a junction stay joined while they move).
struct PartPairs {
  std::vector<std::vector<Eigen::Vector3f>> source, target;
  std::vector<int> source_start_node, source_end_node;
};

// Turns round every target part that runs the other way to its source part (its points nearer
// the source's taken backwards than forwards; the linker's part correspondence does not orient
// parts: an idle frame's arm from the hand to the shoulder was paired with a walk frame's arm from
// the shoulder to the hand). Returns how many parts it turned.
size_t orientTargetParts(PartPairs* pairs);

// The interpolated skeleton's parts at blend t in [0, 1] (Eq. 7-10, with each segment vector's
// direction turned and its length blended, which keeps lengths exactly where Eq. 8's straight
// blend would shorten a segment that turns).
std::vector<std::vector<Eigen::Vector3f>> interpolateSkeleton(const PartPairs& pairs, double t);

// The baseline the reference method improves on: every point blended on its own.
std::vector<std::vector<Eigen::Vector3f>> interpolateSkeletonLinear(const PartPairs& pairs, double t);

struct TransitionOptions {
  int frames = 10;  // in-between frames f
  // Timing: frame k of f sits at u = k / (f + 1); its blend is (1 - ease) u + ease smoothstep(u),
  // so that with ease > 0 the performer leaves the source frame and reaches the target gently
  // instead of at the transition's full speed (0: the reference method's even steps).
  double ease = 1.0;
  // Edge splits (refine.h) that put the frames' mean edge lengths on an even schedule from the
  // source's to the target's, and the switch of connectivity chosen for it (planSwitch).
  bool refine = true;
  MorphOptions morph;
};

// The blend of a frame at time fraction u (see TransitionOptions::ease).
double easedBlend(double u, double ease);

struct TransitionFrames {
  std::vector<double> t;  // time fraction of each frame: (k + 1) / (f + 1)
  std::vector<double> blend;  // its blend of source and target (eased, see TransitionOptions)
  std::vector<Mesh> meshes;
  std::vector<Skeleton> skeletons;
  // Frames 0 .. switch_after - 1 (of `meshes`) have the source's triangles, the rest the target's
  // (planSwitch).
  int switch_after = 0;
  // Diagnostics: vertices that found no facing skeleton point (fell back to the nearest).
  size_t unfacing_vertices = 0;
};

// Where a transition's connectivity switches from the source's to the target's, and the edge
// splits of every frame. Frames 1 .. first_target - 1 (of f) are the source carried forward,
// first_target .. f the target carried back. Unrefined, the mean edge jumps at the switch (by the
// square root of the triangle counts' ratio, and by how much the two carried surfaces differ in
// area: a walk hull carried toward another pose keeps the walk's area, 3 % below the others', and
// the other pose's mesh carried back takes it on) and dips half way. Each frame is split until its
// mean edge is on the highest schedule under every frame's own whose steps are all at most some
// delta, from the source frame's mean edge to the target frame's (docs/transitions.md). Of the
// switches from frame 2 to frame f, the one whose largest step (the source and target frames
// included) is the smallest is taken (the most central of those within 0.5 % of it).
struct SwitchPlan {
  int first_target = 0;
  std::vector<EdgeSplit> source_splits, target_splits;  // planned on each frame's own mesh
  std::vector<size_t> splits;  // [k], k = 0 .. f: how many of its half's splits frame k applies
};
// from_source[k] / from_target[k] (k = 1 .. f; [0] unused): the positions of frame k carried from
// each end. `refine` false: no splits, the switch still chosen.
SwitchPlan planSwitch(const Mesh& source, const Mesh& target, const std::vector<std::vector<Eigen::Vector3f>>& from_source,
                      const std::vector<std::vector<Eigen::Vector3f>>& from_target, bool refine);

// `source` and `target` meshes get normals when they have none; `target` is aligned into the
// source's coordinates. The first frames have the source's connectivity (the source carried toward
// the target), the others the target's (the target carried back), switching where planSwitch
// says, with edge splits where they bring a frame's mean edge onto an even schedule, so every
// frame is closed and whole when both ends are (docs/transitions.md). The skeletons keep the
// source's topology and end on the target's parts.
TransitionFrames interpolateTransition(const Mesh& source, const Mesh& target,
                                       const PartPairs& pairs, const TransitionOptions& options);

// A Skeleton (nodes, parts) from interpolated part polylines with the source's topology.
Skeleton skeletonFromParts(const std::vector<std::vector<Eigen::Vector3f>>& parts,
                           const PartPairs& pairs);

}  // namespace mugen::transition
