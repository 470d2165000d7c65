// One frame's volume to its skeleton: what `mugen-preprocess reconstruct` calls per frame.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "core/skeleton.h"
#include "preprocess/skeleton/skeleton_graph.h"
#include "preprocess/skeleton/thin.h"

namespace mugen::skeleton {

struct SkeletonOptions {
  ThinOptions thin;
  GraphOptions graph;
  // Components of the volume with fewer voxels than this fraction of the largest are dropped
  // before thinning (carving leaves small ghosts where views disagree).
  double min_component_fraction = 0.02;
};

struct SkeletonStats {
  size_t volume_voxels = 0;     // inside voxels given
  size_t dropped_voxels = 0;    // in components below min_component_fraction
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

// Drops 26-components smaller than `fraction` of the largest; returns the voxels dropped.
size_t dropSmallComponents(VoxelVolume& v, double fraction);

}  // namespace mugen::skeleton
