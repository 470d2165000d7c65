// Gradual refinement of a mesh by edge splits, so that a transition's sampling goes from one
// frame's to the other's instead of jumping where the connectivity changes.
//
// The two halves of a transition have the two frames' triangles (docs/transitions.md). At the
// switch both cover nearly the same surface, so their mean edge lengths differ by the square root
// of their triangle counts' ratio: hulls of different poses on one lattice have counts up to 3 %
// apart (a walk frame's 54 004 triangles against an idle frame's 55 376: 1.3 % in edge length,
// six times what the clips change from frame to frame). The coarser frame's half is therefore
// refined step by step toward the finer frame's count: a split puts a vertex at the middle of an
// edge, which changes neither the shape nor the enclosed volume, and keeps the mesh closed and
// whole.
#pragma once

#include <cstdint>
#include <vector>

#include "core/mesh.h"

namespace mugen::transition {

// One edge split: the edge from triangle `first`'s corner `corner` to the next corner, shared
// with triangle `second` (where it runs the other way).
struct EdgeSplit {
  uint32_t first = 0, second = 0;
  uint8_t first_corner = 0, second_corner = 0;
};

// Up to `count` splits of m's longest edges (its own geometry), longest first, no two touching a
// common triangle, so that any prefix of the list can be applied at once. Every edge must be shared
// by exactly two triangles (a closed mesh); an edge that is not is never chosen.
std::vector<EdgeSplit> planSplits(const Mesh& m, size_t count);

// The first `n` splits applied to a mesh with planSplits' mesh's triangles (positions and colours
// may have moved): each adds the edge's midpoint (mean colour) and turns the two triangles into
// four with the same winding. Normals are recomputed when the mesh had them.
Mesh applySplits(const Mesh& m, const std::vector<EdgeSplit>& splits, size_t n);

// The mean over the triangles' edges (each triangle's three; an edge shared by two counts twice).
double meanEdgeLength(const std::vector<Triangle>& triangles, const std::vector<Eigen::Vector3f>& positions);

// How many of `splits` (planned on a mesh with these triangles) to apply, at these positions, for
// the mean edge length (as meanEdgeLength) to come nearest `target`; 0 when it is already at or
// below it. A split of edge ab between triangles abc and bad adds twice |mc| + |md| to the sum of
// the triangles' edges and six edges to their count, so the count follows without applying any.
// *reached* (optional) gets the mean edge length with that many applied.
size_t splitsToMeanEdge(const std::vector<Triangle>& triangles, const std::vector<Eigen::Vector3f>& positions,
                        const std::vector<EdgeSplit>& splits, double target, double* reached = nullptr);

}  // namespace mugen::transition
