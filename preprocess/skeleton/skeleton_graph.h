// From thinned voxels to the skeleton graph: endpoints (one neighbour), junctions (clusters of
// 26-adjacent voxels with three or more neighbours, merged into one node), parts (polylines of
// two-neighbour voxels between them), then simplification: spurs short relative to the body's
// thickness at their junction are pruned, junctions joined by a part shorter than the local
// thickness are merged, limbs the volume fuses with the body are continued along their axis
// (continue_limbs), and each part is oriented with its start at the end nearer the skeleton's
// centroid (the reference method's order, used by the interpolation of eq. 7-10).
#pragma once

#include <string>

#include "core/skeleton.h"
#include "preprocess/skeleton/thin.h"

namespace mugen::skeleton {

struct GraphOptions {
  // A spur (part from a junction to an endpoint) is pruned when shorter than spur_ratio times
  // the radius of the body at its junction (distance transform there), or than min_spur_length.
  // 2.2: a studio hull's shoulder and chest corners leave spurs up to about twice the chest's
  // radius; the shortest limb, the head, is about 2.5 times the radius at the shoulders.
  double spur_ratio = 2.2;
  double min_spur_length = 0.0;  // metres
  // A spur shorter than short_limb_ratio times its junction's radius (but above spur_ratio) is
  // kept only where its end lies higher (+Z) than every junction: the head, the one short limb,
  // is the body's top end, while the hull's other long spurs of that size (a fold between the
  // thighs and the belly in a crouch, a flap between the legs) end low. 0: off.
  double short_limb_ratio = 5.0;
  // ... or where it ends within this fraction of the body's height above its lowest point (a
  // foot, short beside a thick knee in a deep crouch).
  double short_limb_foot_fraction = 0.1;
  // A foot has one end: where a hull resolves the heel, the foot forks at the ankle into a heel
  // and a toe spur. With one_end_per_foot, of the spurs from a junction at the foot level that
  // end there, all but the longest are pruned as spurs elsewhere on the body are (below
  // max(spur_ratio, short_limb_ratio) times the junction's radius).
  bool one_end_per_foot = true;
  // Two junctions joined by a part shorter than merge_ratio times the larger of their radii are
  // one junction (the thinning splits a wide crossing into two close ones).
  double merge_ratio = 1.0;
  // A loop from a junction back to itself, or a cycle through several junctions, shorter than
  // loop_ratio times the radius there is a small tunnel of the volume (carving noise), not a
  // body feature: dropped (for a cycle, the part that closes it).
  double loop_ratio = 4.0;
  // Cut every remaining cycle at its thinnest part (a performer's body has none; a hull has them
  // where a limb touches the body). Off for shapes whose loops are real (a torus).
  bool break_loops = true;
  // Continue a limb the hull fuses with the body (a hanging arm against the chest) along the
  // line of its most proximal straight piece, to where the limb's root lies (docs/skeletons.md).
  bool continue_limbs = true;
  // When the chosen piece cannot be continued, try each more proximal long piece in its place.
  bool continue_retry_proximal = true;
  // Continue only when the junction lies more than this many limb radii off the piece's line.
  double continue_offset_ratio = 3.0;
  // ... and the line leaves the volume within this many limb radii ...
  double continue_exit_ratio = 8.0;
  // ... without getting deeper inside than this many (a line into the body is not a fused limb).
  double continue_depth_ratio = 1.5;
  // The continued limb ends this many limb radii short of where its line leaves the volume.
  double continue_cap_ratio = 1.5;
  // An end within this many junction radii of the junction has run into the torso: not continued.
  double continue_min_join_ratio = 1.2;
  // A joint folded sharply (a squatting knee: the thigh lies over the calf) is one block in the
  // volume, and the thinning rounds its corner off across the inside of the fold, so the bones
  // near the joint are missed. With sharpen_corners, where a part's two straight pieces, each at
  // least twice as long as the body is thick along it, turn by at least corner_min_turn_deg and
  // are joined by a rounded stretch at most corner_span_ratio radii long, the stretch is
  // replaced by the two lines extended to where they meet: when they pass within
  // corner_gap_ratio radii of each other, the meeting point lies within corner_span_ratio radii
  // of both pieces' ends, and the new path stays inside the volume. Not where the farther piece
  // ends at the part's tip (an ankle or a wrist: the foot's curve runs under the ankle-to-toe
  // line, and its corner would be under the heel).
  bool sharpen_corners = true;
  // A human body has five ends (head, hands, feet). Where the tree still has more after the
  // rules above (a coat's tail, a bag on a long strap, a hem), the shortest spur that does not
  // end highest (the head) or lowest but one (the feet) is pruned, until max_ends are left.
  // 0: off.
  int max_ends = 5;
  // A tree with fewer ends than this has a limb fused with the body (arms against the torso,
  // legs joined by a skirt): GraphStats::fused is set. 0: never.
  int fused_below_ends = 5;
  double corner_min_turn_deg = 60;
  double corner_span_ratio = 3.0;
  double corner_gap_ratio = 0.5;
  int smoothing_passes = 2;  // [1/4 1/2 1/4] passes over the inner points of every part
};

struct GraphStats {
  int raw_endpoints = 0, raw_junctions = 0, raw_parts = 0;
  int pruned_spurs = 0, merged_junctions = 0, dropped_loops = 0, broken_loops = 0;
  int continued_limbs = 0;  // limb parts continued through a fused region (continue_limbs)
  int sharpened_corners = 0;  // folded joints restored to their corner (sharpen_corners)
  int pruned_extra_ends = 0;  // spurs pruned beyond the human's five ends (max_ends)
  // One tree with fewer than fused_below_ends ends: limbs fused with the body in this frame.
  bool fused = false;
  int components = 0;  // connected components of the final graph
  int loops = 0;       // independent cycles: parts - nodes + components
};

Skeleton buildSkeleton(const ThinResult& thinned, const GraphOptions& options = {},
                       GraphStats* stats = nullptr);

// Orients every part so that it starts at the end nearer the centroid of all part points.
void orientParts(Skeleton& s);

// Cycle rank (parts - nodes + components) and component count of a skeleton's graph.
int skeletonLoops(const Skeleton& s);
int skeletonComponents(const Skeleton& s);

}  // namespace mugen::skeleton
