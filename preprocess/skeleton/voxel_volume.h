// A frame's occupancy as a dense box of voxels: the working form for thinning. The sparse
// OpenVDB grid the reconstruction writes is copied into the bounding box of its inside voxels
// (plus a margin of empty voxels), which keeps every neighbourhood lookup a fixed offset.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace mugen::skeleton {

struct VoxelVolume {
  std::array<int, 3> dims{0, 0, 0};           // voxels along x, y, z
  std::array<int, 3> origin_ijk{0, 0, 0};     // grid index of voxel (0,0,0) in the source grid
  double voxel_size = 0.005;                  // metres
  // World position of grid index (0,0,0)'s centre; voxel (i,j,k) of the box is at
  // world_origin + voxel_size * (origin_ijk + (i,j,k)).
  Eigen::Vector3d world_origin{0, 0, 0};
  std::vector<uint8_t> inside;  // 1 inside, 0 outside; x fastest, then y, then z

  VoxelVolume() = default;
  VoxelVolume(int nx, int ny, int nz, double voxel, Eigen::Vector3d world_origin_ = {0, 0, 0});

  size_t size() const { return size_t(dims[0]) * dims[1] * dims[2]; }
  size_t index(int i, int j, int k) const {
    return (size_t(k) * dims[1] + j) * dims[0] + i;
  }
  std::array<int, 3> coords(size_t idx) const {
    const int i = int(idx % dims[0]);
    const size_t r = idx / dims[0];
    return {i, int(r % dims[1]), int(r / dims[1])};
  }
  bool contains(int i, int j, int k) const {
    return i >= 0 && j >= 0 && k >= 0 && i < dims[0] && j < dims[1] && k < dims[2];
  }
  uint8_t at(int i, int j, int k) const { return contains(i, j, k) ? inside[index(i, j, k)] : 0; }
  void set(int i, int j, int k, uint8_t v) { inside[index(i, j, k)] = v; }
  Eigen::Vector3f worldPosition(size_t idx) const;
  size_t insideCount() const;

  // Box dims positive, inside has one entry per voxel, voxel size positive and finite.
  void validate(const std::string& where) const;
};

// A copy of `v` with `margin` empty voxels added on every side (world positions unchanged).
VoxelVolume padded(const VoxelVolume& v, int margin);

// 26-connected components of the inside voxels (`labels` optional: one per voxel, -1 outside).
int countComponents26(const VoxelVolume& v, std::vector<int>* labels = nullptr);

// Fills enclosed cavities: outside voxels not 6-connected to the box's border become inside.
// Returns how many voxels were filled. A visual hull's cavities are carving artefacts, and a
// cavity forces a closed surface into any topology-preserving thinning.
size_t fillCavities(VoxelVolume& v);

}  // namespace mugen::skeleton
