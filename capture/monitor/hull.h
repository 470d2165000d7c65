// The monitor's coarse visual hull: a voxel grid over the capture volume carved against every
// camera's silhouette through per-camera lookup tables (voxel -> silhouette pixel, computed once
// with the lens model; blocks of 4^3 voxels are ruled out at once where a camera sees no
// foreground in the rectangle their voxel centres fall in, from a summed-area table), then its
// surface voxels coloured from the camera that faces each best.
// Meant for a live preview at a few centimetres, not for the reconstruction (preprocess/).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "core/rig.h"

namespace mugen::capture::monitor {

struct Surfel {
  Eigen::Vector3f position;  // voxel centre, world metres
  Eigen::Vector3f normal;    // outward, unit
  uint8_t rgb[3];
};

struct HullResult {
  size_t occupied = 0;
  std::vector<Surfel> surface;
  Eigen::AlignedBox3d bounds;  // of the occupied voxels' centres; empty when none
};

class CoarseHull {
 public:
  // Camera i's silhouette is mask_width[i] x mask_height[i]: its image reduced by mask_scale[i]
  // (pixel (u, v) of the mask covers image pixels [u*s, u*s+s) x [v*s, v*s+s)).
  CoarseHull(const Rig& rig, const Eigen::AlignedBox3d& volume, double voxel_m,
             const std::vector<int>& mask_scale);

  // masks[i]: mask_width x mask_height bytes, nonzero = performer, or nullptr (camera not used);
  // colours[i]: the reduced image as RGB8, same size (nullptr: grey). A voxel is kept when every
  // used camera that sees it sees it inside the silhouette and at least `min_views` do.
  HullResult carve(const std::vector<const uint8_t*>& masks, const std::vector<const uint8_t*>& colours,
                   int min_views = 2) const;

  int nx() const { return nx_; }
  int ny() const { return ny_; }
  int nz() const { return nz_; }
  double voxel() const { return voxel_; }
  const Eigen::AlignedBox3d& volume() const { return volume_; }
  int maskWidth(size_t cam) const { return mask_w_[cam]; }
  int maskHeight(size_t cam) const { return mask_h_[cam]; }

 private:
  Eigen::Vector3d centre(int x, int y, int z) const;

  Eigen::AlignedBox3d volume_;
  double voxel_;
  int nx_ = 0, ny_ = 0, nz_ = 0;
  std::vector<int> mask_w_, mask_h_;
  std::vector<Eigen::Vector3d> cam_centres_;
  // lut_[c][voxel]: index into camera c's mask, kOutside where the voxel's centre is not in view.
  std::vector<std::vector<uint32_t>> lut_;
  // Blocks of kBlock^3 voxels: rects_[c][block] bounds the mask pixels of the block's voxel
  // centres in camera c (u0 > u1 where one is out of view), so an empty rectangle empties it.
  static constexpr int kBlock = 4;
  struct BlockRect {
    uint16_t u0, v0, u1, v1;
  };
  int bx_ = 0, by_ = 0, bz_ = 0;
  std::vector<std::vector<BlockRect>> rects_;
};

// The reduction factor for a camera image: the smallest factor (even when above 1, so a Bayer
// cell stays whole) that brings the width to at most max_width.
int maskScaleFor(int width, int max_width = 256);

}  // namespace mugen::capture::monitor
