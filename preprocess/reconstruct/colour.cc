#include "preprocess/reconstruct/colour.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace mugen::reconstruct {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr double kNear = 1e-4;  // metres in front of the camera centre

// Full-resolution pixel -> depth-map pixel (pixel centres stay at integer coordinates).
inline double scaled(double u, double s) { return (u + 0.5) * s - 0.5; }

Eigen::Vector3f sampleBilinear(const Image& img, double u, double v) {
  const double x = std::clamp(u, 0.0, img.width - 1.0), y = std::clamp(v, 0.0, img.height - 1.0);
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const int x1 = std::min(x0 + 1, img.width - 1), y1 = std::min(y0 + 1, img.height - 1);
  const float fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
  auto px = [&](int xi, int yi) {
    const uint8_t* p = img.data.data() + (static_cast<size_t>(yi) * img.width + xi) * 3;
    return Eigen::Vector3f(p[0], p[1], p[2]);
  };
  return (1 - fy) * ((1 - fx) * px(x0, y0) + fx * px(x1, y0)) +
         fy * ((1 - fx) * px(x0, y1) + fx * px(x1, y1));
}

// How deep inside its silhouette each pixel lies (pixels to the nearest background pixel),
// computed over the silhouette's bounding box grown by one pixel: outside it every pixel is
// background (0), and a path to the background from inside crosses that ring, so the values
// are those of the whole image's transform.
struct InsideMap {
  int width = 0, height = 0;  // the image
  int x0 = 0, y0 = 0;         // the box's corner in the image
  cv::Mat dist;               // CV_32F over the box
  float at(int x, int y) const {
    x -= x0, y -= y0;
    if (x < 0 || y < 0 || x >= dist.cols || y >= dist.rows) return 0.f;
    return dist.at<float>(y, x);
  }
};

InsideMap insideMap(const Mask& m) {
  InsideMap out;
  out.width = m.width, out.height = m.height;
  const cv::Mat mask(m.height, m.width, CV_8U, const_cast<uint8_t*>(m.data.data()));
  cv::Rect box = cv::boundingRect(mask);
  if (box.area() == 0) return out;
  box = cv::Rect(box.x - 1, box.y - 1, box.width + 2, box.height + 2) &
        cv::Rect(0, 0, m.width, m.height);
  out.x0 = box.x, out.y0 = box.y;
  cv::distanceTransform(mask(box), out.dist, cv::DIST_L2, 3);
  return out;
}

// A pixel position near the outline moved inward, up the distance map's slope, until it lies
// `rim_px` inside: the pixels at the outline mix the performer with the background behind.
Eigen::Vector2d pullInside(const InsideMap& inside, Eigen::Vector2d px, double rim_px) {
  for (int step = 0; step < 4; ++step) {
    const int x = static_cast<int>(std::lround(px.x())), y = static_cast<int>(std::lround(px.y()));
    if (x < 1 || y < 1 || x >= inside.width - 1 || y >= inside.height - 1) return px;
    const double d = inside.at(x, y);
    if (d >= rim_px) return px;
    const Eigen::Vector2d g(inside.at(x + 1, y) - inside.at(x - 1, y),
                            inside.at(x, y + 1) - inside.at(x, y - 1));
    if (g.norm() < 1e-6) return px;
    px += g.normalized() * (rim_px - d);
  }
  return px;
}

}  // namespace

DepthMap renderDepth(const Mesh& mesh, const Camera& cam, double scale) {
  MUGEN_CHECK(scale > 0 && scale <= 1, "camera " + cam.name, "depth map scale " << scale);
  DepthMap d;
  d.scale = scale;
  d.width = std::max(1, static_cast<int>(std::lround(cam.width * scale)));
  d.height = std::max(1, static_cast<int>(std::lround(cam.height * scale)));
  d.depth.assign(static_cast<size_t>(d.width) * d.height, kInf);

  // Vertices once: scaled pixel position and camera depth (0 where behind the camera).
  std::vector<Eigen::Vector3d> proj(mesh.positions.size());
  tbb::parallel_for(tbb::blocked_range<size_t>(0, proj.size(), 4096),
                    [&](const tbb::blocked_range<size_t>& r) {
                      for (size_t i = r.begin(); i < r.end(); ++i) {
                        const Eigen::Vector3d p = mesh.positions[i].cast<double>();
                        const double z = (cam.cam_from_world * p).z();
                        Eigen::Vector2d px;
                        if (z <= kNear || !cam.project(p, &px)) {
                          proj[i] = Eigen::Vector3d(0, 0, 0);
                          continue;
                        }
                        proj[i] = Eigen::Vector3d(scaled(px.x(), scale), scaled(px.y(), scale), z);
                      }
                    });
  // Serial per camera (the cameras themselves run in parallel): no write races on the buffer.
  for (const Triangle& t : mesh.triangles) {
    const Eigen::Vector3d& a = proj[t[0]];
    const Eigen::Vector3d& b = proj[t[1]];
    const Eigen::Vector3d& c = proj[t[2]];
    if (a.z() <= 0 || b.z() <= 0 || c.z() <= 0) continue;
    const double xmin = std::min({a.x(), b.x(), c.x()}), xmax = std::max({a.x(), b.x(), c.x()});
    const double ymin = std::min({a.y(), b.y(), c.y()}), ymax = std::max({a.y(), b.y(), c.y()});
    const int x0 = std::max(0, static_cast<int>(std::ceil(xmin)));
    const int x1 = std::min(d.width - 1, static_cast<int>(std::floor(xmax)));
    const int y0 = std::max(0, static_cast<int>(std::ceil(ymin)));
    const int y1 = std::min(d.height - 1, static_cast<int>(std::floor(ymax)));
    if (x0 > x1 || y0 > y1) continue;
    const double area = (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
    if (std::abs(area) < 1e-12) continue;
    const double inv_area = 1.0 / area;
    const double iza = 1 / a.z(), izb = 1 / b.z(), izc = 1 / c.z();
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        // Barycentric weights of the pixel centre; either winding is rasterized (back faces
        // occlude just as well).
        const double w0 = ((b.x() - x) * (c.y() - y) - (b.y() - y) * (c.x() - x)) * inv_area;
        const double w1 = ((c.x() - x) * (a.y() - y) - (c.y() - y) * (a.x() - x)) * inv_area;
        const double w2 = 1 - w0 - w1;
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        // 1/z is linear in screen space: perspective-correct depth.
        const float z = static_cast<float>(1.0 / (w0 * iza + w1 * izb + w2 * izc));
        float& dst = d.depth[static_cast<size_t>(y) * d.width + x];
        if (z < dst) dst = z;
      }
  }
  return d;
}

bool visibleIn(const DepthMap& d, const Camera& cam, const Eigen::Vector3d& p, double tol) {
  const double z = (cam.cam_from_world * p).z();
  Eigen::Vector2d px;
  if (z <= kNear || !cam.project(p, &px) || !cam.inImage(px)) return false;
  const int x = static_cast<int>(std::floor(scaled(px.x(), d.scale) + 0.5));
  const int y = static_cast<int>(std::floor(scaled(px.y(), d.scale) + 0.5));
  if (x < 0 || y < 0 || x >= d.width || y >= d.height) return false;
  // The vertex lies on the surface that made the map: hidden only when something nearer than
  // the tolerance covers its pixel.
  const float here = d.at(x, y);
  return !(z > here + tol);
}

namespace {

void checkImages(const std::vector<Camera>& cameras, const std::vector<Image>& images) {
  MUGEN_CHECK(cameras.size() == images.size(), "colour",
              cameras.size() << " cameras but " << images.size() << " images");
  for (size_t c = 0; c < cameras.size(); ++c) {
    const Image& img = images[c];
    MUGEN_CHECK(img.format == PixelFormat::kRgb8 && img.width == cameras[c].width &&
                    img.height == cameras[c].height && img.data.size() == img.expectedSize(),
                "camera " + cameras[c].name,
                "colour image must be RGB8 " << cameras[c].width << "x" << cameras[c].height);
  }
}

// How deep inside its silhouette each pixel lies, per camera: colour samples near the outline
// are taken from deeper inside (pullInside). Empty without silhouettes or with rim_px 0.
std::vector<InsideMap> insideMaps(const std::vector<Camera>& cameras,
                                  const std::vector<Mask>* silhouettes, double rim_px) {
  std::vector<InsideMap> inside;
  if (!silhouettes || rim_px <= 0) return inside;
  MUGEN_CHECK(silhouettes->size() == cameras.size(), "colour",
              cameras.size() << " cameras but " << silhouettes->size() << " silhouettes");
  for (size_t c = 0; c < cameras.size(); ++c) {
    const Mask& m = (*silhouettes)[c];
    MUGEN_CHECK(m.width == cameras[c].width && m.height == cameras[c].height &&
                    m.data.size() == static_cast<size_t>(m.width) * m.height,
                "camera " + cameras[c].name,
                "silhouette is not " << cameras[c].width << "x" << cameras[c].height);
  }
  inside.resize(cameras.size());
  tbb::parallel_for(size_t{0}, cameras.size(),
                    [&](size_t c) { inside[c] = insideMap((*silhouettes)[c]); });
  return inside;
}

// Per vertex: the most frontal camera that sees it (and the second, when blended).
struct Choice {
  std::vector<int> best, second;
  std::vector<uint8_t> seen;
};

// Colours every vertex some camera sees from the most frontal one (blended with the second when
// asked); the others keep their colour and are marked unseen.
Choice sampleCameras(Mesh* mesh, const std::vector<Camera>& cameras,
                     const std::vector<Image>& images, const ColourParams& p, double tol,
                     const std::vector<DepthMap>& depths, const std::vector<InsideMap>& inside) {
  const size_t nv = mesh->positions.size();
  std::vector<Eigen::Vector3d> centres(cameras.size());
  for (size_t c = 0; c < cameras.size(); ++c) centres[c] = cameras[c].center();
  Choice ch{std::vector<int>(nv, -1), std::vector<int>(nv, -1), std::vector<uint8_t>(nv, 0)};
  auto sample = [&](int c, const Eigen::Vector3d& v) {
    Eigen::Vector2d px;
    cameras[c].project(v, &px);
    if (!inside.empty()) px = pullInside(inside[c], px, p.rim_px);
    return sampleBilinear(images[c], px.x(), px.y());
  };
  tbb::parallel_for(tbb::blocked_range<size_t>(0, nv, 1024), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i < r.end(); ++i) {
      const Eigen::Vector3d v = mesh->positions[i].cast<double>();
      const Eigen::Vector3d n = mesh->normals[i].cast<double>().normalized();
      double c1 = -1, c2 = -1;
      int b1 = -1, b2 = -1;
      for (size_t c = 0; c < cameras.size(); ++c) {
        const double cosang = n.dot((centres[c] - v).normalized());
        if (cosang < p.min_cos || cosang <= c2) continue;
        if (!visibleIn(depths[c], cameras[c], v, tol)) continue;
        if (cosang > c1) {
          c2 = c1, b2 = b1;
          c1 = cosang, b1 = static_cast<int>(c);
        } else {
          c2 = cosang, b2 = static_cast<int>(c);
        }
      }
      if (b1 < 0) continue;
      ch.seen[i] = 1;
      Eigen::Vector3f colour = sample(b1, v);
      if (p.blend_two && b2 >= 0 && c2 >= p.second_min_ratio * c1) {
        const Eigen::Vector3f col2 = sample(b2, v);
        colour = (static_cast<float>(c1) * colour + static_cast<float>(c2) * col2) /
                 static_cast<float>(c1 + c2);
        ch.second[i] = b2;
      }
      ch.best[i] = b1;
      for (int k = 0; k < 3; ++k)
        mesh->colors[i][k] = static_cast<uint8_t>(std::clamp(std::lround(colour[k]), 0L, 255L));
    }
  });
  return ch;
}

// Vertices no camera sees (deep in a concavity, under the feet) take the mean of their
// coloured neighbours, front by front, so the mesh has no grey holes. Returns how many.
size_t fillUnseen(Mesh* mesh, const std::vector<uint8_t>& seen) {
  const size_t nv = mesh->positions.size();
  std::vector<std::vector<uint32_t>> nbr(nv);
  for (const Triangle& t : mesh->triangles)
    for (int k = 0; k < 3; ++k) {
      nbr[t[k]].push_back(t[(k + 1) % 3]);
      nbr[t[k]].push_back(t[(k + 2) % 3]);
    }
  size_t filled = 0;
  std::vector<uint8_t> done = seen;
  bool changed = true;
  while (changed) {
    changed = false;
    std::vector<std::pair<uint32_t, Rgb>> updates;
    for (size_t i = 0; i < nv; ++i) {
      if (done[i]) continue;
      Eigen::Vector3f sum = Eigen::Vector3f::Zero();
      int count = 0;
      for (uint32_t j : nbr[i])
        if (done[j]) {
          sum += Eigen::Vector3f(mesh->colors[j][0], mesh->colors[j][1], mesh->colors[j][2]);
          ++count;
        }
      if (count == 0) continue;
      sum /= static_cast<float>(count);
      updates.emplace_back(static_cast<uint32_t>(i),
                           Rgb{static_cast<uint8_t>(std::lround(sum[0])),
                               static_cast<uint8_t>(std::lround(sum[1])),
                               static_cast<uint8_t>(std::lround(sum[2]))});
    }
    for (const auto& [i, c] : updates) {
      mesh->colors[i] = c;
      done[i] = 1;
      ++filled;
      changed = true;
    }
  }
  return filled;
}

}  // namespace

void colourMesh(Mesh* mesh, const std::vector<Camera>& cameras, const std::vector<Image>& images,
                const ColourParams& p, double voxel_size, ColourStats* stats,
                const std::vector<Mask>* silhouettes) {
  checkImages(cameras, images);
  const size_t nv = mesh->positions.size();
  if (mesh->normals.size() != nv) mesh->computeNormals();
  mesh->colors.assign(nv, Rgb{128, 128, 128});
  ColourStats st;
  st.vertices = nv;
  st.chosen_per_camera.assign(cameras.size(), 0);
  if (nv == 0) {
    if (stats) *stats = st;
    return;
  }
  std::vector<DepthMap> depths(cameras.size());
  tbb::parallel_for(size_t{0}, cameras.size(), [&](size_t c) {
    depths[c] = renderDepth(*mesh, cameras[c], p.depth_map_scale);
  });
  const std::vector<InsideMap> inside = insideMaps(cameras, silhouettes, p.rim_px);
  const Choice ch =
      sampleCameras(mesh, cameras, images, p, p.depth_tolerance * voxel_size, depths, inside);
  for (size_t i = 0; i < nv; ++i) {
    if (!ch.seen[i]) continue;
    ++st.seen;
    ++st.chosen_per_camera[ch.best[i]];
    if (ch.second[i] >= 0) ++st.blended;
  }
  if (st.seen < nv && st.seen > 0) st.filled = fillUnseen(mesh, ch.seen);
  if (stats) *stats = st;
}

}  // namespace mugen::reconstruct
