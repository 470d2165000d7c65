// Topology-preserving curve thinning of a voxel volume (after Saito and Toriwaki's sequential
// thinning on the Euclidean distance transform, the reference method's choice). Voxels are
// peeled in order of increasing distance to the outside; within one distance level the peeling
// runs in six directional sub-passes, and a voxel is removed only if it is simple (removing it
// changes no component, cavity or tunnel: see topology.h) and is not the tip of a curve. What
// remains is one voxel thick, has the topology of the input and runs through the middle of the
// limbs, because the voxels deepest inside are the last ones examined.
#pragma once

#include <cstdint>
#include <vector>

#include "preprocess/skeleton/voxel_volume.h"

namespace mugen::skeleton {

struct ThinOptions {
  // A curve tip is kept only where the object is at least this thick (distance to the outside,
  // voxels). Below it, one-voxel bumps of the surface would each leave a spur behind.
  double min_tip_radius_voxels = 2.0;
  // Fill enclosed cavities first (a cavity would leave a closed surface, not a curve).
  bool fill_cavities = true;
};

struct ThinResult {
  // The skeleton voxels in a box one voxel larger than the input on every side (same world
  // positions as the input's voxels).
  VoxelVolume skeleton;
  std::vector<uint32_t> squared_distance;  // per voxel of `skeleton`'s box, in voxels^2
  std::vector<size_t> voxels;              // indices of the skeleton voxels, ascending
  size_t input_voxels = 0;
  size_t cavity_voxels_filled = 0;
  size_t removed = 0;
};

// Throws mugen::Error (naming `where`) for a malformed volume.
ThinResult thin(const VoxelVolume& volume, const ThinOptions& options = {},
                const std::string& where = "thinning");

}  // namespace mugen::skeleton
