// Exact squared Euclidean distance transform on a voxel box (Felzenszwalb–Huttenlocher lower
// envelope of parabolas, one pass per axis): for every inside voxel, the squared distance in
// voxels to the nearest outside voxel; 0 outside. Everything beyond the box counts as outside.
#pragma once

#include <cstdint>
#include <vector>

#include "preprocess/skeleton/voxel_volume.h"

namespace mugen::skeleton {

std::vector<uint32_t> squaredDistanceTransform(const VoxelVolume& v);

}  // namespace mugen::skeleton
