#include "preprocess/reconstruct/segment_fusion.h"

#include <tbb/parallel_for.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "preprocess/reconstruct/carve.h"
#include "preprocess/reconstruct/segment.h"

namespace mugen::reconstruct {
namespace {

constexpr int kRimPx = 2;

// Shadow-like: the background test says background (not differsFromPlate), the difference is
// above the noise, the plate has chroma, and the pixel lies along the plate's colour at a
// brightness ratio below alpha_max.
bool shadowLike(const float I[3], const float B[3], const SegmentParams& p, float alpha_max) {
  if (differsFromPlate(I, B, p)) return false;
  const float d0 = I[0] - B[0], d1 = I[1] - B[1], d2 = I[2] - B[2];
  const float noise = static_cast<float>(p.noise_floor);
  if (d0 * d0 + d1 * d1 + d2 * d2 <= noise * noise) return false;
  const float bb = B[0] * B[0] + B[1] * B[1] + B[2] * B[2];
  if (std::sqrt(bb) < static_cast<float>(p.dark_floor)) return false;
  const float alpha = (I[0] * B[0] + I[1] * B[1] + I[2] * B[2]) / bb;
  return alpha < alpha_max;
}

// Grades of one voxel centre in one camera: -1 not seen, 0 clear background, 1 ambiguous,
// 2 clear foreground. The same pixel rule as the carve (centre, floor(u + 0.5)).
int grade(const Camera& cam, const Mask& clear, const Mask& lenient, const Eigen::Vector3d& p) {
  Eigen::Vector2d px;
  if (!cam.project(p, &px)) return -1;
  const int i = static_cast<int>(std::floor(px.x() + 0.5));
  const int j = static_cast<int>(std::floor(px.y() + 0.5));
  if (i < 0 || j < 0 || i >= cam.width || j >= cam.height) return -1;
  if (clear.at(i, j)) return 2;
  return lenient.at(i, j) ? 1 : 0;
}

}  // namespace

Mask ambiguousPixels(const Image& image, const Image& plate, const SegmentParams& p,
                     double alpha_max) {
  MUGEN_CHECK(image.format == PixelFormat::kRgb8 && plate.format == PixelFormat::kRgb8 &&
                  image.width == plate.width && image.height == plate.height &&
                  image.data.size() == image.expectedSize() &&
                  plate.data.size() == plate.expectedSize(),
              "ambiguousPixels", "image and plate must be RGB8 of one size");
  cv::Mat img(image.height, image.width, CV_8UC3, const_cast<uint8_t*>(image.data.data()));
  cv::Mat bg(plate.height, plate.width, CV_8UC3, const_cast<uint8_t*>(plate.data.data()));
  cv::Mat imgf = img, bgf = bg;
  if (p.blur_px > 0) {
    const cv::Size k(2 * p.blur_px + 1, 2 * p.blur_px + 1);
    cv::blur(img, imgf, k);
    cv::blur(bg, bgf, k);
  }
  Mask out(image.width, image.height);
  constexpr float kScale = 1.0f / 255.0f;
  const float amax = static_cast<float>(alpha_max);
  for (int y = 0; y < image.height; ++y) {
    const uint8_t* a = imgf.ptr<uint8_t>(y);
    const uint8_t* b = bgf.ptr<uint8_t>(y);
    uint8_t* o = out.data.data() + static_cast<size_t>(y) * image.width;
    for (int x = 0; x < image.width; ++x, a += 3, b += 3) {
      const float I[3] = {a[0] * kScale, a[1] * kScale, a[2] * kScale};
      const float B[3] = {b[0] * kScale, b[1] * kScale, b[2] * kScale};
      o[x] = shadowLike(I, B, p, amax) ? 255 : 0;
    }
  }
  return out;
}

std::vector<Mask> fuseSilhouettes(const std::vector<Camera>& cameras,
                                  const std::vector<Mask>& clear,
                                  const std::vector<Mask>& ambiguous,
                                  const Eigen::AlignedBox3d& volume, const CarveParams& carve,
                                  const FusionParams& params, FusionStats* stats) {
  const size_t nc = cameras.size();
  MUGEN_CHECK(clear.size() == nc && ambiguous.size() == nc, "fuseSilhouettes",
              nc << " cameras but " << clear.size() << " silhouettes and " << ambiguous.size()
                 << " ambiguous masks");
  // Lenient silhouettes: clear or ambiguous. Their hull holds every voxel no camera clearly
  // rules out.
  // Ambiguous pixels within kRimPx of a clear silhouette are its outline's mixed pixels (the
  // performer blended with the plate), not a lost part: they stay out.
  std::vector<Mask> lenient = clear;
  for (size_t c = 0; c < nc; ++c) {
    if (ambiguous[c].data.empty()) continue;
    MUGEN_CHECK(ambiguous[c].width == clear[c].width && ambiguous[c].height == clear[c].height,
                "fuseSilhouettes", "camera " << cameras[c].name << ": mask sizes differ");
    Mask near = clear[c];
    cv::Mat m(near.height, near.width, CV_8UC1, near.data.data());
    cv::dilate(m, m, cv::getStructuringElement(cv::MORPH_ELLIPSE,
                                               cv::Size(2 * kRimPx + 1, 2 * kRimPx + 1)));
    for (size_t i = 0; i < lenient[c].data.size(); ++i)
      if (ambiguous[c].data[i] && !near.data[i]) lenient[c].data[i] = 255;
  }
  HullGrid::Ptr hull = carveHull(cameras, lenient, volume, carve);
  hull->tree().voxelizeActiveTiles();
  std::vector<openvdb::Coord> voxels;
  voxels.reserve(hull->activeVoxelCount());
  for (auto it = hull->cbeginValueOn(); it; ++it) voxels.push_back(it.getCoord());

  // Each voxel on its own: the clear cameras must be most of the cameras that see it. Near the
  // floor the performer's own shadow lies beside the feet, where half the cameras see a foot.
  const double vs = carve.voxel_size;
  std::vector<uint8_t> rescued(voxels.size(), 0);
  tbb::parallel_for(size_t{0}, voxels.size(), [&](size_t v) {
    const openvdb::Coord& q = voxels[v];
    const Eigen::Vector3d p(q.x() * vs, q.y() * vs, q.z() * vs);
    int seen = 0, clear_n = 0, amb = 0;
    for (size_t c = 0; c < nc; ++c) {
      const int g = grade(cameras[c], clear[c], lenient[c], p);
      if (g < 0) continue;
      ++seen;
      clear_n += g == 2;
      amb += g == 1;
    }
    rescued[v] = amb > 0 && p.z() >= params.min_height && clear_n >= carve.min_views &&
                 clear_n >= params.min_clear_fraction * seen;
  });
  HullGrid::Ptr kept = HullGrid::create(false);
  kept->setTransform(hull->transform().copy());
  auto acc = kept->getAccessor();
  size_t n_rescued = 0;
  for (size_t v = 0; v < voxels.size(); ++v)
    if (rescued[v]) {
      acc.setValueOn(voxels[v], true);
      ++n_rescued;
    }

  // The rescued voxels' ambiguous pixels join each camera's silhouette.
  std::vector<Mask> fused = clear;
  std::vector<size_t> restored(nc, 0);
  if (n_rescued > 0) {
    tbb::parallel_for(size_t{0}, nc, [&](size_t c) {
      const Mask foot = projectHull(*kept, cameras[c]);
      Mask grown = fused[c];
      for (size_t i = 0; i < grown.data.size(); ++i)
        if (lenient[c].data[i] && foot.data[i]) grown.data[i] = 255;
      // Shading leaves specks of clear background inside a part of the floor's hue; within the
      // rescued footprint a closing (2 px disc) fills them.
      cv::Mat g(grown.height, grown.width, CV_8UC1, grown.data.data());
      cv::morphologyEx(g, g, cv::MORPH_CLOSE,
                       cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(5, 5)),
                       cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
      for (size_t i = 0; i < grown.data.size(); ++i)
        if (!fused[c].data[i] && grown.data[i] && foot.data[i]) {
          fused[c].data[i] = 255;
          ++restored[c];
        }
    });
  }
  if (stats) {
    stats->voxels_lenient = voxels.size();
    stats->voxels_rescued = n_rescued;
    stats->restored_px = restored;
  }
  return fused;
}

std::vector<Mask> fuseFrameSilhouettes(const Rig& rig, const std::vector<Image>& images,
                                       const std::vector<Image>& plates,
                                       const ReconstructConfig& config,
                                       const std::vector<Mask>& clear,
                                       const Eigen::AlignedBox3d& volume, FusionStats* stats) {
  const size_t nc = rig.cameras.size();
  MUGEN_CHECK(images.size() == nc && plates.size() == nc, "fuseFrameSilhouettes",
              nc << " cameras but " << images.size() << " images and " << plates.size()
                 << " plates");
  std::vector<Mask> ambiguous(nc);
  tbb::parallel_for(size_t{0}, nc, [&](size_t c) {
    const SegmentParams& sp = config.segmentFor(rig.cameras[c].name);
    if (sp.method == SegmentParams::Method::kBackground && !plates[c].empty())
      ambiguous[c] = ambiguousPixels(images[c], plates[c], sp, config.fusion.ambiguous_alpha);
  });
  return fuseSilhouettes(rig.cameras, clear, ambiguous, volume, config.carve, config.fusion,
                         stats);
}

}  // namespace mugen::reconstruct
