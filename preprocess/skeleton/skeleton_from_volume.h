// One frame's volume to its skeleton: what `mugen-preprocess reconstruct` calls per frame.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>

#include "core/skeleton.h"
#include "preprocess/skeleton/skeleton_graph.h"
#include "preprocess/skeleton/thin.h"

namespace mugen::skeleton {

// The defaults are for a performer's visual hull (what `mugen-preprocess reconstruct` thins):
// the hull is opened before thinning and the graph's loops are cut, so that a human gives one
// tree with its five ends. faithful() keeps whatever topology the volume has.
struct SkeletonOptions {
  ThinOptions thin;
  GraphOptions graph;
  // Components of the volume with fewer voxels than this fraction of the largest are dropped
  // before thinning (carving leaves small ghosts where views disagree).
  double min_component_fraction = 0.02;
  // Morphological opening by a ball of this radius (metres) before thinning; 0: none. 2.5 cm
  // rounds off the wedges and ridges a visual hull grows where few cameras see the body (each
  // would leave a spur), and is thinner than a wrist.
  double open_radius = 0.025;
  // Limbs the opening erases whole (thinner than its ball along all their length in the hull)
  // are put back where an opening at half the radius keeps them, when they hold at least this
  // fraction of the opened body's voxels (morphology.h, restoreErasedLimbs). 0: none.
  double restore_limb_fraction = 0.0075;

  // Volumes finer than this (metres) are thinned at the nearest integer multiple of their voxel
  // size at or below it (0: at their own). A performer's skeleton needs no finer voxels than
  // 1 cm (its bars are in centimetres), and the skeleton then does not depend on the voxel size
  // the hull was carved at; thinning 2.5 mm voxels costs 64 times as much.
  double working_voxel = 0.01;

  // Only the largest body (26-component, by voxels, after the small ones are dropped) is the
  // performer and is thinned; the others (a second person, a ball) stay in the clip's mesh and
  // are listed in SkeletonStats::bodies.
  bool performer_only = true;

  // No opening, loops kept, the volume's own voxels: the skeleton has exactly the volume's
  // components and loops.
  static SkeletonOptions faithful() {
    SkeletonOptions o;
    o.open_radius = 0;
    o.working_voxel = 0;
    o.graph.break_loops = false;
    o.graph.continue_limbs = false;
    o.graph.sharpen_corners = false;
    o.graph.one_end_per_foot = false;
    o.graph.short_limb_ratio = 0;
    o.graph.max_ends = 0;
    o.graph.fused_below_ends = 0;
    o.performer_only = false;
    return o;
  }
};

// One body of a frame's volume: its voxels (at the working voxel size) and their centroid.
struct Body {
  size_t voxels = 0;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
};

struct SkeletonStats {
  size_t volume_voxels = 0;     // inside voxels given
  // With performer_only: every body that passed min_component_fraction, largest first; the
  // first is the performer the skeleton belongs to.
  std::vector<Body> bodies;
  size_t dropped_voxels = 0;    // in components below min_component_fraction
  size_t opened_voxels = 0;     // removed by the opening
  size_t restored_voxels = 0;   // put back: limbs the opening erased whole
  double open_radius = 0;       // metres: the opening's radius used (0: none)
  size_t skeleton_voxels = 0;   // after thinning
  GraphStats graph;
  int parts = 0, endpoints = 0, junctions = 0;
  double thin_ms = 0, graph_ms = 0;
};
nlohmann::json toJson(const SkeletonStats& s);

// Throws mugen::Error naming `where` (e.g. "take/x frame 17") for a malformed volume. An empty
// volume gives an invalid skeleton (valid = false), not an error.
Skeleton skeletonFromVolume(const VoxelVolume& volume, const SkeletonOptions& options = {},
                            SkeletonStats* stats = nullptr, const std::string& where = "volume");
// The same from a ClipFrame::volume (OpenVDB stream bytes, see volume_vdb.h).
Skeleton skeletonFromVdbStream(const std::vector<uint8_t>& vdb_stream,
                               const SkeletonOptions& options = {}, SkeletonStats* stats = nullptr,
                               const std::string& where = "volume");

// The first half of skeletonFromVolume: the working voxels, the clean-up and the thinning (what
// buildSkeleton(result, options.graph) turns into the skeleton). For comparing graph options on
// one thinning.
ThinResult thinForSkeleton(const VoxelVolume& volume, const SkeletonOptions& options = {},
                           const std::string& where = "volume");

// Drops 26-components smaller than `fraction` of the largest; returns the voxels dropped.
size_t dropSmallComponents(VoxelVolume& v, double fraction);
// Keeps only the largest 26-component; returns every component, largest first (ties: the one
// with the lowest voxel index first, so the choice does not depend on anything but the volume).
std::vector<Body> keepLargestBody(VoxelVolume& v);

}  // namespace mugen::skeleton
