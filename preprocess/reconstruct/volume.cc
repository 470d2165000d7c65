#include "preprocess/reconstruct/volume.h"

#include <spdlog/spdlog.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "preprocess/reconstruct/carve.h"

namespace mugen::reconstruct {
namespace {

// A camera's field of view as a bound on the undistorted normalized coordinates, so that a point
// far outside the view cannot wrap into the image through the distortion polynomial.
struct View {
  const Camera* cam;
  double max_x, max_y;
};

View viewOf(const Camera& c) {
  View v{&c, 0, 0};
  for (double u : {0.0, 0.5, 1.0})
    for (double w : {0.0, 0.5, 1.0}) {
      const Eigen::Vector2d px(u * c.width, w * c.height);
      const Eigen::Vector2d n((px.x() - c.cx) / c.fx, (px.y() - c.cy) / c.fy);
      const Eigen::Vector2d un = c.undistort(n);
      v.max_x = std::max(v.max_x, std::abs(un.x()));
      v.max_y = std::max(v.max_y, std::abs(un.y()));
    }
  v.max_x *= 1.05;
  v.max_y *= 1.05;
  return v;
}

bool sees(const View& v, const Eigen::Vector3d& p) {
  const Eigen::Vector3d q = v.cam->cam_from_world * p;
  if (q.z() <= 0 || std::abs(q.x()) > v.max_x * q.z() || std::abs(q.y()) > v.max_y * q.z())
    return false;
  Eigen::Vector2d px;
  return v.cam->project(p, &px) && v.cam->inImage(px);
}

nlohmann::json boxJson(const Eigen::AlignedBox3d& b) {
  return {{"min", {b.min().x(), b.min().y(), b.min().z()}},
          {"max", {b.max().x(), b.max().y(), b.max().z()}}};
}

}  // namespace

std::optional<Eigen::AlignedBox3d> viewedVolume(const std::vector<Camera>& cameras, int min_views,
                                                const VolumeRule& rule) {
  MUGEN_CHECK(!cameras.empty(), "capture volume", "no cameras");
  std::vector<View> views;
  Eigen::Vector3d mid = Eigen::Vector3d::Zero();
  for (const Camera& c : cameras) {
    views.push_back(viewOf(c));
    mid += c.center();
  }
  mid /= static_cast<double>(cameras.size());
  double spread = 0;
  Eigen::AlignedBox2d xy;
  for (const Camera& c : cameras) {
    spread += (c.center() - mid).head<2>().norm();
    xy.extend(c.center().head<2>());
  }
  spread /= static_cast<double>(cameras.size());
  // A rig surrounds its performer: the search stays inside the cameras' extent (grown a little).
  // Beyond it only cameras looking outwards across the rig see, and the cones of their
  // silhouettes meet there in phantoms.
  xy.min().array() -= rule.extent_growth * spread;
  xy.max().array() += rule.extent_growth * spread;
  const Eigen::Vector2i n = ((xy.max() - xy.min()) / rule.step).array().ceil().cast<int>().max(1);
  const int nz = std::max(1, static_cast<int>(std::ceil((rule.reach_z - rule.floor_z) / rule.step)));
  using Box = std::optional<Eigen::AlignedBox3d>;
  auto join = [](Box a, const Box& b) {
    if (!a) return b;
    if (b) a->extend(*b);
    return a;
  };
  return tbb::parallel_reduce(
      tbb::blocked_range<int>(0, n.x() + 1), Box{},
      [&](const tbb::blocked_range<int>& r, Box box) {
        for (int i = r.begin(); i != r.end(); ++i)
          for (int j = 0; j <= n.y(); ++j)
            for (int k = 0; k <= nz; ++k) {
              const Eigen::Vector3d p(xy.min().x() + i * rule.step, xy.min().y() + j * rule.step,
                                      std::min(rule.reach_z, rule.floor_z + k * rule.step));
              int seen = 0;
              for (const View& v : views) seen += sees(v, p);
              if (seen < min_views) continue;
              if (!box) box = Eigen::AlignedBox3d(p, p);
              box->extend(p);
            }
        return box;
      },
      join);
}

nlohmann::json DerivedVolume::toJson() const {
  return {{"viewed", boxJson(viewed)},
          {"box", boxJson(box)},
          {"frames_sampled", frames_sampled},
          {"coarse_voxels", coarse_voxels}};
}

namespace {

// The bounding box of a coarse hull's voxels seen by at least phantom_view_share of the cameras
// that see its best-seen voxel (each voxel's centre in front of a camera and inside its image).
Eigen::AlignedBox3d wellSeenBox(const HullGrid& grid, const std::vector<Camera>& cameras,
                                const VolumeRule& rule) {
  const double h = rule.coarse_voxel;
  std::vector<std::pair<Eigen::Vector3d, int>> seen;
  int best = 0;
  for (auto it = grid.cbeginValueOn(); it; ++it) {
    const openvdb::Coord c = it.getCoord();
    const Eigen::Vector3d p(c.x() * h, c.y() * h, c.z() * h);
    int n = 0;
    for (const Camera& cam : cameras) {
      Eigen::Vector2d px;
      n += cam.project(p, &px) && cam.inImage(px);
    }
    best = std::max(best, n);
    seen.emplace_back(p, n);
  }
  const int need = static_cast<int>(std::ceil(rule.phantom_view_share * best - 1e-9));
  Eigen::AlignedBox3d box;
  for (const auto& [p, n] : seen)
    if (n >= need) box.extend(p - Eigen::Vector3d::Constant(h / 2)), box.extend(p + Eigen::Vector3d::Constant(h / 2));
  return box;
}

}  // namespace

DerivedVolume deriveCaptureVolume(const std::vector<Camera>& cameras, const CarveParams& carve,
                                  uint32_t frame_count,
                                  const std::function<std::vector<Mask>(uint32_t)>& silhouettes,
                                  const VolumeRule& rule) {
  const auto viewed = viewedVolume(cameras, carve.min_views, rule);
  MUGEN_CHECK(viewed.has_value(), "capture volume",
              "no point between the floor and " << rule.reach_z << " m is seen by "
                                                << carve.min_views
                                                << " cameras (carve.min_views); name a "
                                                   "carve.capture_volume in the config");
  DerivedVolume out;
  out.viewed = *viewed;
  MUGEN_CHECK(frame_count > 0, "capture volume", "the take has no frames");
  const uint32_t samples = std::min<uint32_t>(frame_count, std::max(1, rule.max_samples));
  for (uint32_t s = 0; s < samples; ++s) {
    const uint32_t f = samples == 1 ? 0
                                    : static_cast<uint32_t>(std::llround(
                                          double(s) * (frame_count - 1) / double(samples - 1)));
    if (out.frames_sampled.empty() || out.frames_sampled.back() != f) out.frames_sampled.push_back(f);
  }
  CarveParams coarse = carve;
  coarse.voxel_size = rule.coarse_voxel;
  coarse.capture_volume.reset();
  // Where only a few of many cameras see, their silhouettes' cones meet in phantoms; the body
  // itself is seen by a good share of a rig.
  coarse.min_views = std::max(carve.min_views, static_cast<int>(std::ceil(
                                                   rule.tighten_view_share * cameras.size())));
  Eigen::AlignedBox3d hull_box;  // empty
  for (uint32_t f : out.frames_sampled) {
    const auto grid = carveHull(cameras, silhouettes(f), out.viewed, coarse);
    out.coarse_voxels += grid->activeVoxelCount();
    if (grid->activeVoxelCount() == 0) continue;
    hull_box.extend(wellSeenBox(*grid, cameras, rule));
  }
  MUGEN_CHECK(!hull_box.isEmpty(), "capture volume",
              "no silhouette of the " << out.frames_sampled.size()
                                      << " sampled frames carves anything in the space the "
                                         "cameras see; name a carve.capture_volume in the config");
  hull_box.min().array() -= rule.margin;
  hull_box.max().array() += rule.margin;
  hull_box.max().z() += std::max(0.0, rule.top_margin - rule.margin);
  out.box = hull_box.intersection(out.viewed);
  out.box.min().z() = std::max(out.box.min().z(), rule.floor_z);
  return out;
}

}  // namespace mugen::reconstruct
