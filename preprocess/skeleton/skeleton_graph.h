// From thinned voxels to the skeleton graph: endpoints (one neighbour), junctions (clusters of
// 26-adjacent voxels with three or more neighbours, merged into one node), parts (polylines of
// two-neighbour voxels between them), then simplification: spurs short relative to the body's
// thickness at their junction are pruned, junctions joined by a part shorter than the local
// thickness are merged, and each part is oriented with its start at the end nearer the
// skeleton's centroid (the reference method's order, used by the interpolation of eq. 7-10).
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
  int smoothing_passes = 2;  // [1/4 1/2 1/4] passes over the inner points of every part
};

struct GraphStats {
  int raw_endpoints = 0, raw_junctions = 0, raw_parts = 0;
  int pruned_spurs = 0, merged_junctions = 0, dropped_loops = 0, broken_loops = 0;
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
