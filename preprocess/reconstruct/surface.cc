#include "preprocess/reconstruct/surface.h"

#include <openvdb/tools/TopologyToLevelSet.h>
#include <openvdb/tools/VolumeToMesh.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "preprocess/reconstruct/silhouette_sums.h"

namespace mugen::reconstruct {
namespace {

// Vertex neighbours through triangle edges, compressed rows, each row sorted and unique so that
// the smoothing is deterministic.
struct Adjacency {
  std::vector<uint32_t> offsets, neighbours;
};

Adjacency buildAdjacency(const Mesh& mesh) {
  const size_t n = mesh.positions.size();
  Adjacency a;
  a.offsets.assign(n + 1, 0);
  for (const Triangle& t : mesh.triangles)
    for (uint32_t v : t) a.offsets[v + 1] += 2;
  for (size_t i = 0; i < n; ++i) a.offsets[i + 1] += a.offsets[i];
  std::vector<uint32_t> fill(a.offsets.begin(), a.offsets.end() - 1);
  a.neighbours.resize(a.offsets[n]);
  for (const Triangle& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) {
      a.neighbours[fill[t[k]]++] = t[(k + 1) % 3];
      a.neighbours[fill[t[k]]++] = t[(k + 2) % 3];
    }
  // Each row sorted and made unique, then the rows packed together again.
  uint32_t out = 0;
  for (size_t i = 0; i < n; ++i) {
    const auto b = a.neighbours.begin() + a.offsets[i], e = a.neighbours.begin() + a.offsets[i + 1];
    std::sort(b, e);
    const auto last = std::unique(b, e);
    a.offsets[i] = out;
    out = static_cast<uint32_t>(std::copy(b, last, a.neighbours.begin() + out) -
                                a.neighbours.begin());
  }
  a.offsets[n] = out;
  a.neighbours.resize(out);
  return a;
}

void umbrellaStep(const Adjacency& a, double factor, std::vector<Eigen::Vector3f>* pos,
                  std::vector<Eigen::Vector3f>* scratch) {
  const auto& p = *pos;
  auto& out = *scratch;
  out.resize(p.size());
  tbb::parallel_for(tbb::blocked_range<size_t>(0, p.size(), 4096),
                    [&](const tbb::blocked_range<size_t>& r) {
                      for (size_t i = r.begin(); i < r.end(); ++i) {
                        const uint32_t b = a.offsets[i], e = a.offsets[i + 1];
                        if (b == e) {
                          out[i] = p[i];
                          continue;
                        }
                        Eigen::Vector3d mean = Eigen::Vector3d::Zero();
                        for (uint32_t k = b; k < e; ++k) mean += p[a.neighbours[k]].cast<double>();
                        mean /= static_cast<double>(e - b);
                        out[i] = (p[i].cast<double>() + factor * (mean - p[i].cast<double>()))
                                     .cast<float>();
                      }
                    });
  pos->swap(out);
}

}  // namespace

void taubinSmooth(Mesh* mesh, int iterations, double lambda, double mu) {
  if (iterations <= 0 || mesh->positions.empty()) return;
  const Adjacency a = buildAdjacency(*mesh);
  std::vector<Eigen::Vector3f> scratch;
  for (int it = 0; it < iterations; ++it) {
    umbrellaStep(a, lambda, &mesh->positions, &scratch);
    umbrellaStep(a, mu, &mesh->positions, &scratch);
  }
}

int removeSmallComponents(Mesh* mesh, double min_fraction, int min_triangles,
                          size_t* triangles_removed) {
  if (triangles_removed) *triangles_removed = 0;
  if (mesh->triangles.empty()) return 0;
  std::vector<int> labels;
  const int n = mesh->connectedComponents(&labels);
  // Labels are not promised to be dense: count by label value.
  std::vector<size_t> tri_count;
  for (const Triangle& t : mesh->triangles) {
    const int l = labels[t[0]];
    if (l >= static_cast<int>(tri_count.size())) tri_count.resize(l + 1, 0);
    ++tri_count[l];
  }
  const size_t largest = *std::max_element(tri_count.begin(), tri_count.end());
  const double keep_from = std::max<double>(min_triangles, min_fraction * largest);
  std::vector<uint8_t> keep(tri_count.size());
  int removed = 0;
  for (size_t l = 0; l < tri_count.size(); ++l) {
    keep[l] = tri_count[l] >= keep_from;
    if (tri_count[l] > 0 && !keep[l]) ++removed;
  }
  (void)n;
  std::vector<Triangle> tris;
  tris.reserve(mesh->triangles.size());
  for (const Triangle& t : mesh->triangles)
    if (keep[labels[t[0]]]) tris.push_back(t);
  if (triangles_removed) *triangles_removed = mesh->triangles.size() - tris.size();
  mesh->triangles.swap(tris);

  // Drop the vertices no triangle uses any more, keeping the others' order.
  std::vector<uint32_t> remap(mesh->positions.size(), UINT32_MAX);
  for (const Triangle& t : mesh->triangles)
    for (uint32_t v : t) remap[v] = 0;
  uint32_t next = 0;
  for (size_t i = 0; i < remap.size(); ++i)
    if (remap[i] == 0) {
      remap[i] = next;
      mesh->positions[next] = mesh->positions[i];
      if (!mesh->normals.empty()) mesh->normals[next] = mesh->normals[i];
      if (!mesh->colors.empty()) mesh->colors[next] = mesh->colors[i];
      ++next;
    }
  mesh->positions.resize(next);
  if (!mesh->normals.empty()) mesh->normals.resize(next);
  if (!mesh->colors.empty()) mesh->colors.resize(next);
  for (Triangle& t : mesh->triangles)
    for (uint32_t& v : t) v = remap[v];
  return removed;
}

namespace {

// Silhouette membership with the mask bilinearly interpolated between pixel centres (pixel (x, y)
// covers [x - 0.5, x + 0.5)): 0.5 is the boundary. Cameras that do not see the point do not vote,
// as in the carve. The projection is inlined per camera; the cameras are asked in any order (a
// point is inside only when none rejects it), the last one to reject first.
class SilhouetteTest {
 public:
  SilhouetteTest(const std::vector<Camera>& cameras, const std::vector<Mask>& masks) {
    MUGEN_CHECK(cameras.size() == masks.size(), "silhouette refinement",
                cameras.size() << " cameras but " << masks.size() << " silhouettes");
    for (size_t c = 0; c < cameras.size(); ++c) {
      MUGEN_CHECK(masks[c].width == cameras[c].width && masks[c].height == cameras[c].height &&
                      cameras[c].width >= 2 && cameras[c].height >= 2,
                  "silhouette refinement, camera " + cameras[c].name,
                  "silhouette is " << masks[c].width << "x" << masks[c].height << ", camera image is "
                                   << cameras[c].width << "x" << cameras[c].height);
      const Camera& cam = cameras[c];
      views_.push_back({cam.cam_from_world.linear(), cam.cam_from_world.translation(), cam.fx,
                        cam.fy, cam.cx, cam.cy, cam.distortion, !cam.distortion.isZero(),
                        cam.width, cam.height, &masks[c], SilhouetteSums()});
    }
    MUGEN_CHECK(views_.size() <= 64, "silhouette refinement", "at most 64 cameras");
    tbb::parallel_for(size_t{0}, views_.size(),
                      [&](size_t c) { views_[c].sums = SilhouetteSums(masks[c]); });
  }

  // One camera's view of the line p + s n: its camera-frame point is q0 + s dq.
  struct Ray {
    size_t camera;
    Eigen::Vector3d q0, dq;
  };

  // The cameras that may reject some point of the segment p + s n, |s| <= reach, into rays[]
  // (returns how many): those where the segment's image does not lie (with a pixel to spare,
  // for the bilinear footprint and the lens's bending) in silhouette only. The others would say
  // "inside" for every point of it.
  size_t mayReject(const Eigen::Vector3d& p, const Eigen::Vector3d& n, double reach,
                   Ray* rays) const {
    size_t k = 0;
    for (size_t c = 0; c < views_.size(); ++c) {
      const View& v = views_[c];
      const Ray ray{c, v.R * p + v.t, v.R * n};
      double ua, va, ub, vb;
      if (pixel(v, ray.q0 - reach * ray.dq, &ua, &va) &&
          pixel(v, ray.q0 + reach * ray.dq, &ub, &vb)) {
        const long i0 = std::max(0L, static_cast<long>(std::floor(std::min(ua, ub))) - 1);
        const long i1 = std::min<long>(v.width - 1, static_cast<long>(std::floor(std::max(ua, ub))) + 2);
        const long j0 = std::max(0L, static_cast<long>(std::floor(std::min(va, vb))) - 1);
        const long j1 = std::min<long>(v.height - 1, static_cast<long>(std::floor(std::max(va, vb))) + 2);
        if (v.sums.count(i0, i1, j0, j1) == static_cast<uint64_t>(i1 - i0 + 1) * (j1 - j0 + 1))
          continue;
      }
      rays[k++] = ray;
    }
    return k;
  }

  // Whether no camera of rays[0, k) rejects the point at offset s. *first: the ray to ask first,
  // updated to the one that rejected.
  bool inside(double s, const Ray* rays, size_t k, size_t* first) const {
    if (*first < k && rejects(rays[*first], s)) return false;
    for (size_t r = 0; r < k; ++r)
      if (r != *first && rejects(rays[r], s)) {
        *first = r;
        return false;
      }
    return true;
  }

 private:
  struct View {
    Eigen::Matrix3d R;
    Eigen::Vector3d t;
    double fx, fy, cx, cy;
    Distortion d;
    bool distorted;
    int width, height;
    const Mask* mask;
    SilhouetteSums sums;
  };

  // Camera::project and Camera::inImage from the camera-frame point q: the pixel, and whether
  // the camera sees it.
  static bool pixel(const View& v, const Eigen::Vector3d& q, double* u, double* w) {
    if (!(q.z() > 0)) return false;
    double x = q.x() / q.z(), y = q.y() / q.z();
    if (v.distorted) {
      const double r2 = x * x + y * y;
      const double radial = 1 + r2 * (v.d.k1 + r2 * (v.d.k2 + r2 * v.d.k3));
      const double xd = x * radial + 2 * v.d.p1 * x * y + v.d.p2 * (r2 + 2 * x * x);
      const double yd = y * radial + v.d.p1 * (r2 + 2 * y * y) + 2 * v.d.p2 * x * y;
      x = xd, y = yd;
    }
    *u = v.fx * x + v.cx, *w = v.fy * y + v.cy;
    return *u >= 0 && *w >= 0 && *u < v.width && *w < v.height;
  }

  // The interpolated mask below one half, where the camera sees the ray's point at offset s.
  bool rejects(const Ray& ray, double s) const {
    const View& v = views_[ray.camera];
    double u, w;
    return pixel(v, ray.q0 + s * ray.dq, &u, &w) && interpolate(*v.mask, u, w) < 0.5;
  }

  // The 0/1 mask bilinearly interpolated at pixel coordinates (pixel centres at integers).
  static double interpolate(const Mask& m, double px, double py) {
    const double x = std::clamp(px, 0.0, m.width - 1.0), y = std::clamp(py, 0.0, m.height - 1.0);
    const int x0 = std::min(static_cast<int>(x), m.width - 2), y0 = std::min(static_cast<int>(y), m.height - 2);
    const uint8_t* row = m.data.data() + static_cast<size_t>(y0) * m.width + x0;
    const bool a = row[0] != 0, b = row[1] != 0, c = row[m.width] != 0, d = row[m.width + 1] != 0;
    if (a == b && b == c && c == d) return a ? 1.0 : 0.0;
    const double fx = x - x0, fy = y - y0;
    return (1 - fy) * ((1 - fx) * a + fx * b) + fy * ((1 - fx) * c + fx * d);
  }

  std::vector<View> views_;
};

}  // namespace

size_t refineToSilhouettes(Mesh* mesh, const std::vector<Camera>& cameras, const std::vector<Mask>& silhouettes,
                           double reach, int steps) {
  const SilhouetteTest test(cameras, silhouettes);
  if (mesh->normals.size() != mesh->positions.size()) mesh->computeNormals();
  std::vector<char> moved(mesh->positions.size(), 0);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, mesh->positions.size(), 1024),
                    [&](const tbb::blocked_range<size_t>& r) {
    SilhouetteTest::Ray rays[64];
    for (size_t i = r.begin(); i < r.end(); ++i) {
      const Eigen::Vector3d p = mesh->positions[i].cast<double>();
      const Eigen::Vector3d n = mesh->normals[i].cast<double>().normalized();
      if (!n.allFinite()) continue;
      double in = -reach, out = reach;  // offsets along n: inside the hull at `in`, outside at `out`
      const size_t k = test.mayReject(p, n, reach, rays);
      size_t first = 0;
      if (!test.inside(in, rays, k, &first) || test.inside(out, rays, k, &first)) continue;
      for (int step = 0; step < steps; ++step) {
        const double mid = 0.5 * (in + out);
        (test.inside(mid, rays, k, &first) ? in : out) = mid;
      }
      mesh->positions[i] = (p + 0.5 * (in + out) * n).cast<float>();
      moved[i] = 1;
    }
  });
  mesh->computeNormals();
  return static_cast<size_t>(std::count(moved.begin(), moved.end(), 1));
}

Mesh hullToMesh(const HullGrid& hull, const SurfaceParams& params, SurfaceStats* stats) {
  SurfaceStats local;
  SurfaceStats& st = stats ? *stats : local;
  st = {};
  Mesh mesh;
  if (hull.activeVoxelCount() == 0) return mesh;

  // The zero crossing lies halfway between kept and carved voxel centres.
  std::vector<openvdb::Vec3s> points;
  std::vector<openvdb::Vec3I> tris;
  std::vector<openvdb::Vec4I> quads;
  if (params.closing_steps == 0 && params.levelset_smoothing == 0) {
    // No level-set work asked for: -1 inside, +1 outside puts every edge crossing at the
    // midpoint, which is where a level set of the topology has it, for a fraction of the cost.
    openvdb::FloatGrid::Ptr field = openvdb::FloatGrid::create(
        openvdb::FloatTree::Ptr(new openvdb::FloatTree(hull.tree(), 1.0f, -1.0f,
                                                       openvdb::TopologyCopy())));
    field->setTransform(hull.transform().copy());
    field->setGridClass(openvdb::GRID_LEVEL_SET);
    openvdb::tools::volumeToMesh(*field, points, tris, quads, 0.0, params.adaptivity, true);
  } else {
    auto sdf = openvdb::tools::topologyToLevelSet(hull, /*halfWidth=*/3, params.closing_steps,
                                                  /*dilation=*/0, params.levelset_smoothing);
    openvdb::tools::volumeToMesh(*sdf, points, tris, quads, 0.0, params.adaptivity, true);
  }
  st.quads = quads.size();

  mesh.positions.resize(points.size());
  for (size_t i = 0; i < points.size(); ++i)
    mesh.positions[i] = Eigen::Vector3f(points[i].x(), points[i].y(), points[i].z());
  mesh.triangles.reserve(tris.size() + 2 * quads.size());
  // volumeToMesh winds its polygons clockwise seen from outside: every one is reversed.
  for (const auto& t : tris) mesh.triangles.push_back({t[0], t[2], t[1]});
  for (const auto& q : quads) {
    // Reversed quad a d c b, split along its shorter diagonal.
    const uint32_t a = q[0], b = q[1], c = q[2], d = q[3];
    const float ac = (mesh.positions[a] - mesh.positions[c]).squaredNorm();
    const float bd = (mesh.positions[b] - mesh.positions[d]).squaredNorm();
    if (ac <= bd) {
      mesh.triangles.push_back({a, d, c});
      mesh.triangles.push_back({a, c, b});
    } else {
      mesh.triangles.push_back({a, d, b});
      mesh.triangles.push_back({d, c, b});
    }
  }
  std::vector<int> labels;
  st.components_found = mesh.connectedComponents(&labels);
  st.components_removed = removeSmallComponents(&mesh, params.min_component_fraction,
                                                params.min_component_triangles,
                                                &st.triangles_removed);
  taubinSmooth(&mesh, params.smoothing_iterations, params.smoothing_lambda, params.smoothing_mu);
  mesh.computeNormals();
  st.vertices = mesh.positions.size();
  st.triangles = mesh.triangles.size();
  st.closed = mesh.isClosed();
  return mesh;
}

}  // namespace mugen::reconstruct
