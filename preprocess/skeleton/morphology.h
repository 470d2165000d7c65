// Morphological opening of a voxel volume by a ball of lattice offsets: the erosion keeps the
// voxels deeper than the radius (every voxel within the radius inside; exact Euclidean distances
// on the lattice), the dilation grows them back by the radius. The radii here are a few voxels,
// so scanning the ball's offsets from the inside voxels is cheaper than two distance transforms
// over the whole box, with the same result. The opening removes what a ball of that radius
// cannot reach: the ridges and wedges a visual hull grows where few cameras see the body, and
// bumps thinner than the ball, which would otherwise leave spurs in the skeleton.
#pragma once

#include <cstddef>

#include "preprocess/skeleton/voxel_volume.h"

namespace mugen::skeleton {

// Opens `v` in place by a ball of `radius_voxels` (<= 0: nothing). Returns the voxels removed.
// With `half`, also writes there `v` opened by a ball of half the radius.
size_t openByBall(VoxelVolume& v, double radius_voxels, VoxelVolume* half = nullptr);

// Puts back the limbs an opening erased whole. A hull can make a limb (a forearm swung behind
// the back) thinner than the opening's ball along all its length; the opening then removes it
// entirely, where it should only have rounded off the hull's wedges and bumps. The voxels that
// `half_opened` (the same volume opened by half the radius, openByBall's `half`) has and
// `opened` lacks form pieces; each of at least `min_voxels` voxels that touches `opened` is
// added to it (a forearm is about 1 % of a body; smaller pieces, bumps and the edges of wedges,
// stay removed). Returns the voxels added.
size_t restoreErasedLimbs(const VoxelVolume& half_opened, VoxelVolume& opened, size_t min_voxels);

// The volume at `factor` times the voxel size: a coarse voxel is inside when at least half of
// its factor^3 fine voxels are (so the surface neither grows nor shrinks on average). World
// positions are kept: a coarse voxel's centre is the centre of its block.
VoxelVolume downsampled(const VoxelVolume& v, int factor);

}  // namespace mugen::skeleton
