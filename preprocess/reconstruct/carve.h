// The visual hull on an OpenVDB grid: a voxel is kept only where every camera that sees it sees
// silhouette there (and enough cameras see it at all). Coarse to fine: a cell whose whole image
// footprint is silhouette in every camera is filled at once, one whose footprint is background
// in one camera is dropped at once, and only the mixed cells are split, down to single voxels.
// Includes OpenVDB: only for reconstruct's own .cc files.
#pragma once

#include <openvdb/openvdb.h>

#include <Eigen/Geometry>
#include <vector>

#include "core/camera.h"
#include "preprocess/reconstruct/config.h"
#include "preprocess/reconstruct/mask.h"

namespace mugen::reconstruct {

// The hull's voxels: index ijk has its centre at ijk * voxel_size in the world (metres), the
// same lattice for every frame, so grids of a take line up. Active voxels are inside.
using HullGrid = openvdb::BoolGrid;

struct CarveStats {
  size_t cells_tested = 0;   // footprint tests (coarse to fine) or voxel tests (dense)
  size_t cells_full = 0;     // filled whole
  size_t cells_empty = 0;    // dropped whole
  size_t voxels_tested = 0;  // single voxels decided by their centre
  size_t voxels_kept = 0;    // active voxels of the result
  Eigen::Vector3i lattice = Eigen::Vector3i::Zero();  // voxels per axis of the carved box
};

// cameras[i] sees silhouettes[i] (same size as the camera's image). Throws mugen::Error when the
// counts or sizes disagree, the box is empty or the voxel size is not positive.
HullGrid::Ptr carveHull(const std::vector<Camera>& cameras, const std::vector<Mask>& silhouettes,
                        const Eigen::AlignedBox3d& volume, const CarveParams& params,
                        CarveStats* stats = nullptr);

// Every voxel of the same lattice tested on its own: the reference for the coarse-to-fine carve
// (identical result) and its benchmark.
HullGrid::Ptr carveHullDense(const std::vector<Camera>& cameras,
                             const std::vector<Mask>& silhouettes,
                             const Eigen::AlignedBox3d& volume, const CarveParams& params,
                             CarveStats* stats = nullptr);

// The hull seen by one camera: every boundary voxel's cube filled into an image-sized mask.
// Conservative: seen obliquely a cube reaches up to sqrt(3)/2 voxel beyond its centre, so the
// outline grows by about half a voxel; the meshed surface (colour.h: renderDepth) does not.
Mask projectHull(const HullGrid& hull, const Camera& camera);

// Grid <-> bytes of an OpenVDB stream (io::Stream), as kept in ClipFrame::volume.
std::vector<uint8_t> hullToBytes(const HullGrid& hull);
HullGrid::Ptr hullFromBytes(const std::vector<uint8_t>& bytes, const std::string& where);

}  // namespace mugen::reconstruct
