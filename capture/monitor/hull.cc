#include "capture/monitor/hull.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"

namespace mugen::capture::monitor {

namespace {
constexpr uint32_t kOutside = std::numeric_limits<uint32_t>::max();
}

int maskScaleFor(int width, int max_width) {
  int s = 1;
  while (width / s > max_width) s = s == 1 ? 2 : s + 2;
  return s;
}

CoarseHull::CoarseHull(const Rig& rig, const Eigen::AlignedBox3d& volume, double voxel_m,
                       const std::vector<int>& mask_scale)
    : volume_(volume), voxel_(voxel_m) {
  MUGEN_CHECK(voxel_m > 0 && std::isfinite(voxel_m), "monitor --voxel", "must be a positive size, got " << voxel_m);
  MUGEN_CHECK(!volume.isEmpty(), "monitor", "the capture volume is empty");
  MUGEN_CHECK(mask_scale.size() == rig.cameras.size(), "monitor",
              "the rig has " << rig.cameras.size() << " cameras, the daemon " << mask_scale.size());
  const Eigen::Vector3d size = volume.sizes();
  nx_ = std::max(1, static_cast<int>(std::ceil(size.x() / voxel_m)));
  ny_ = std::max(1, static_cast<int>(std::ceil(size.y() / voxel_m)));
  nz_ = std::max(1, static_cast<int>(std::ceil(size.z() / voxel_m)));
  const size_t n = static_cast<size_t>(nx_) * ny_ * nz_;
  MUGEN_CHECK(n <= (size_t{1} << 27), "monitor --voxel",
              voxel_m << " m gives " << n << " voxels over the capture volume; use a coarser voxel");
  for (size_t c = 0; c < rig.cameras.size(); ++c) {
    const Camera& cam = rig.cameras[c];
    const int s = std::max(1, mask_scale[c]);
    const int mw = cam.width / s, mh = cam.height / s;
    mask_w_.push_back(mw);
    mask_h_.push_back(mh);
    cam_centres_.push_back(cam.center());
    std::vector<uint32_t> lut(n);
    tbb::parallel_for(0, nz_, [&](int z) {
      for (int y = 0; y < ny_; ++y)
        for (int x = 0; x < nx_; ++x) {
          const size_t v = (static_cast<size_t>(z) * ny_ + y) * nx_ + x;
          Eigen::Vector2d px;
          uint32_t idx = kOutside;
          if (cam.project(centre(x, y, z), &px) && cam.inImage(px)) {
            const int u = std::min(mw - 1, static_cast<int>(px.x()) / s);
            const int w = std::min(mh - 1, static_cast<int>(px.y()) / s);
            if (u >= 0 && w >= 0) idx = static_cast<uint32_t>(w * mw + u);
          }
          lut[v] = idx;
        }
    });
    lut_.push_back(std::move(lut));
  }
  // Per block and camera, the rectangle of mask pixels its voxel centres fall in.
  bx_ = (nx_ + kBlock - 1) / kBlock;
  by_ = (ny_ + kBlock - 1) / kBlock;
  bz_ = (nz_ + kBlock - 1) / kBlock;
  for (size_t c = 0; c < lut_.size(); ++c) {
    std::vector<BlockRect> rects(static_cast<size_t>(bx_) * by_ * bz_);
    tbb::parallel_for(0, bz_, [&](int bz) {
      for (int by = 0; by < by_; ++by)
        for (int bx = 0; bx < bx_; ++bx) {
          BlockRect r{std::numeric_limits<uint16_t>::max(), std::numeric_limits<uint16_t>::max(), 0, 0};
          bool seen = true;
          for (int z = bz * kBlock; z < std::min(nz_, bz * kBlock + kBlock) && seen; ++z)
            for (int y = by * kBlock; y < std::min(ny_, by * kBlock + kBlock) && seen; ++y)
              for (int x = bx * kBlock; x < std::min(nx_, bx * kBlock + kBlock); ++x) {
                const uint32_t idx = lut_[c][(static_cast<size_t>(z) * ny_ + y) * nx_ + x];
                if (idx == kOutside) {
                  seen = false;
                  break;
                }
                const auto u = static_cast<uint16_t>(idx % mask_w_[c]), v = static_cast<uint16_t>(idx / mask_w_[c]);
                r.u0 = std::min(r.u0, u), r.u1 = std::max(r.u1, u), r.v0 = std::min(r.v0, v), r.v1 = std::max(r.v1, v);
              }
          if (!seen) r = BlockRect{1, 0, 0, 0};  // u0 > u1: cannot rule the block out
          rects[(static_cast<size_t>(bz) * by_ + by) * bx_ + bx] = r;
        }
    });
    rects_.push_back(std::move(rects));
  }
}

Eigen::Vector3d CoarseHull::centre(int x, int y, int z) const {
  return volume_.min() + voxel_ * Eigen::Vector3d(x + 0.5, y + 0.5, z + 0.5);
}

HullResult CoarseHull::carve(const std::vector<const uint8_t*>& masks, const std::vector<const uint8_t*>& colours,
                             int min_views) const {
  const size_t n = static_cast<size_t>(nx_) * ny_ * nz_;
  std::vector<size_t> used;
  for (size_t c = 0; c < masks.size() && c < lut_.size(); ++c)
    if (masks[c]) used.push_back(c);
  std::vector<uint8_t> occ(n, 0);
  HullResult out;
  if (used.empty()) return out;
  std::vector<const uint32_t*> luts;
  std::vector<const uint8_t*> used_masks;
  for (size_t c : used) {
    luts.push_back(lut_[c].data());
    used_masks.push_back(masks[c]);
  }
  // Summed-area tables of the silhouettes: a block whose voxel centres a camera sees all inside
  // a rectangle without foreground is empty, with no voxel looked at.
  std::vector<std::vector<uint32_t>> sats(used.size());
  tbb::parallel_for(size_t{0}, used.size(), [&](size_t k) {
    const int w = mask_w_[used[k]], h = mask_h_[used[k]];
    auto& sat = sats[k];
    sat.assign(static_cast<size_t>(w + 1) * (h + 1), 0);
    for (int y = 0; y < h; ++y) {
      uint32_t row = 0;
      for (int x = 0; x < w; ++x) {
        row += used_masks[k][static_cast<size_t>(y) * w + x] != 0;
        sat[static_cast<size_t>(y + 1) * (w + 1) + x + 1] = sat[static_cast<size_t>(y) * (w + 1) + x + 1] + row;
      }
    }
  });
  auto blockEmpty = [&](size_t block) {
    for (size_t k = 0; k < used.size(); ++k) {
      const BlockRect& r = rects_[used[k]][block];
      if (r.u0 > r.u1) continue;  // some voxel centre out of view: this camera cannot rule it out
      const int w1 = mask_w_[used[k]] + 1;
      const auto& sat = sats[k];
      const uint32_t sum = sat[static_cast<size_t>(r.v1 + 1) * w1 + r.u1 + 1] - sat[static_cast<size_t>(r.v0) * w1 + r.u1 + 1] -
                           sat[static_cast<size_t>(r.v1 + 1) * w1 + r.u0] + sat[static_cast<size_t>(r.v0) * w1 + r.u0];
      if (sum == 0) return true;
    }
    return false;
  };
  // 1. Carve, block by block: a voxel goes at the first camera that sees it outside its
  //    silhouette. Each task owns whole z-slices, so per-slice counts need no lock.
  std::vector<size_t> counts(nz_, 0);
  tbb::parallel_for(0, bz_, [&](int bz) {
    for (int by = 0; by < by_; ++by)
      for (int bx = 0; bx < bx_; ++bx) {
        if (blockEmpty((static_cast<size_t>(bz) * by_ + by) * bx_ + bx)) continue;
        for (int z = bz * kBlock; z < std::min(nz_, bz * kBlock + kBlock); ++z)
          for (int y = by * kBlock; y < std::min(ny_, by * kBlock + kBlock); ++y)
            for (int x = bx * kBlock; x < std::min(nx_, bx * kBlock + kBlock); ++x) {
              const size_t v = (static_cast<size_t>(z) * ny_ + y) * nx_ + x;
              int views = 0;
              bool in = true;
              for (size_t k = 0; k < luts.size(); ++k) {
                const uint32_t idx = luts[k][v];
                if (idx == kOutside) continue;
                if (!used_masks[k][idx]) {
                  in = false;
                  break;
                }
                ++views;
              }
              occ[v] = in && views >= min_views;
              counts[z] += occ[v];
            }
      }
  });
  // 2. Surface voxels (an empty 6-neighbour or the grid's edge), normal from the empty sides,
  //    colour from the camera that looks most squarely at that normal. Slices are joined in
  //    order, so the result does not depend on the thread count.
  std::vector<std::vector<Surfel>> slices(nz_);
  tbb::parallel_for(0, nz_, [&](int z) {
    if (!counts[z]) return;
    auto at = [&](int x, int y, int zz) {
      if (x < 0 || y < 0 || zz < 0 || x >= nx_ || y >= ny_ || zz >= nz_) return false;
      return occ[(static_cast<size_t>(zz) * ny_ + y) * nx_ + x] != 0;
    };
    for (int y = 0; y < ny_; ++y)
      for (int x = 0; x < nx_; ++x) {
        const size_t v = (static_cast<size_t>(z) * ny_ + y) * nx_ + x;
        if (!occ[v]) continue;
        Eigen::Vector3d nrm(at(x - 1, y, z) - at(x + 1, y, z), at(x, y - 1, z) - at(x, y + 1, z),
                            at(x, y, z - 1) - at(x, y, z + 1));
        const bool edge = !at(x - 1, y, z) || !at(x + 1, y, z) || !at(x, y - 1, z) || !at(x, y + 1, z) ||
                          !at(x, y, z - 1) || !at(x, y, z + 1);
        if (!edge) continue;
        const Eigen::Vector3d p = centre(x, y, z);
        if (nrm.squaredNorm() == 0) nrm = p - volume_.center();
        nrm.normalize();
        Surfel s{p.cast<float>(), nrm.cast<float>(), {160, 160, 160}};
        double best = -2;
        for (size_t c : used) {
          const uint32_t idx = lut_[c][v];
          if (idx == kOutside || !colours[c]) continue;
          const double d = nrm.dot((cam_centres_[c] - p).normalized());
          if (d > best) {
            best = d;
            std::copy_n(colours[c] + 3 * static_cast<size_t>(idx), 3, s.rgb);
          }
        }
        slices[z].push_back(s);
      }
  });
  for (size_t c : counts) out.occupied += c;
  // The occupied voxels' extremes are surface voxels.
  for (auto& s : slices) {
    for (const Surfel& p : s) out.bounds.extend(p.position.cast<double>());
    out.surface.insert(out.surface.end(), s.begin(), s.end());
  }
  return out;
}

}  // namespace mugen::capture::monitor
