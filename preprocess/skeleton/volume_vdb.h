// Between the reconstruction's sparse OpenVDB grids and the dense box thinning works on. The
// grids arrive as the bytes of an OpenVDB stream (ClipFrame::volume), so this header needs no
// OpenVDB: only volume_vdb.cc includes it.
//
// Accepted grids (the first grid of the stream): BoolGrid or MaskGrid (active voxels and
// active tiles are inside), FloatGrid/DoubleGrid level sets (negative values are inside,
// including the interior beyond the narrow band), other FloatGrid/DoubleGrid (active and > 0).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Geometry>  // core/mesh.h uses AlignedBox3f

#include "core/mesh.h"
#include "preprocess/skeleton/voxel_volume.h"

namespace mugen::skeleton {

// Throws mugen::Error naming `where` for bytes that are no OpenVDB stream, a stream without
// grids, a grid of another type, a non-uniform transform or an empty grid.
VoxelVolume volumeFromVdbStream(const std::vector<uint8_t>& bytes, const std::string& where);

// The volume as a BoolGrid stream (index ijk of the grid is voxel origin_ijk + (i,j,k)).
std::vector<uint8_t> vdbStreamFromVolume(const VoxelVolume& v);

// The inside of a closed mesh on the lattice ijk * voxel_size (OpenVDB meshToLevelSet). For
// tests and benchmarks that need a body's volume without carving it.
VoxelVolume voxelizeMesh(const Mesh& mesh, double voxel_size, const std::string& where);

}  // namespace mugen::skeleton
