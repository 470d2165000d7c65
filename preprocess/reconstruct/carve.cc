#include "preprocess/reconstruct/carve.h"

#include <openvdb/io/Stream.h>
#include <openvdb/tools/Prune.h>
#include <tbb/blocked_range.h>
#include <tbb/combinable.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "core/error.h"
#include "preprocess/reconstruct/silhouette_sums.h"

namespace mugen::reconstruct {
namespace {

using openvdb::Coord;
using BoolTree = HullGrid::TreeType;
using Accessor = openvdb::tree::ValueAccessor<BoolTree>;

// How one camera sees one cell.
enum class Footprint {
  kNotSeen,      // the whole cell is behind the camera or outside its image
  kEmpty,        // inside the image, all background: the cell is carved
  kFull,         // inside the image, all silhouette
  kPartialFull,  // partly outside the image, silhouette wherever it is inside
  kMixed,        // anything else: decided by the children
};

// One camera prepared for many projections: the pinhole and lens model inlined, the silhouette's
// summed-area table for O(1) footprint tests.
class View {
 public:
  View(const Camera& cam, const Mask& mask, const std::string& where)
      : w_(cam.width), h_(cam.height), mask_(mask.data.data()) {
    MUGEN_CHECK(mask.width == cam.width && mask.height == cam.height, where,
                "silhouette is " << mask.width << "x" << mask.height << ", camera image is "
                                 << cam.width << "x" << cam.height);
    R_ = cam.cam_from_world.linear();
    t_ = cam.cam_from_world.translation();
    fx_ = cam.fx, fy_ = cam.fy, cx_ = cam.cx, cy_ = cam.cy;
    d_ = cam.distortion;
    distorted_ = !d_.isZero();
    // The image border in normalized (undistorted) coordinates bounds everything the camera can
    // see; beyond it the polynomial lens model may fold back, so it is not evaluated there.
    nx0_ = ny0_ = 1e300;
    nx1_ = ny1_ = -1e300;
    r2max_ = 0;
    const int kSteps = 32;
    for (int i = 0; i <= kSteps; ++i) {
      const double s = static_cast<double>(i) / kSteps;
      const Eigen::Vector2d border[4] = {{s * w_ - 0.5, -0.5},
                                         {s * w_ - 0.5, h_ - 0.5},
                                         {-0.5, s * h_ - 0.5},
                                         {w_ - 0.5, s * h_ - 0.5}};
      for (const auto& px : border) {
        Eigen::Vector2d n((px.x() - cx_) / fx_, (px.y() - cy_) / fy_);
        if (distorted_) n = cam.undistort(n);
        nx0_ = std::min(nx0_, n.x()), nx1_ = std::max(nx1_, n.x());
        ny0_ = std::min(ny0_, n.y()), ny1_ = std::max(ny1_, n.y());
        r2max_ = std::max(r2max_, n.squaredNorm());
      }
    }
    r2max_ *= 1.21;
    sums_ = SilhouetteSums(mask);
  }

  // Normalized distorted coordinates -> pixel (OpenCV's model: k1 k2 p1 p2 k3).
  void toPixel(double x, double y, double* u, double* v) const {
    if (distorted_) {
      const double r2 = x * x + y * y;
      const double radial = 1 + r2 * (d_.k1 + r2 * (d_.k2 + r2 * d_.k3));
      const double xd = x * radial + 2 * d_.p1 * x * y + d_.p2 * (r2 + 2 * x * x);
      const double yd = y * radial + d_.p1 * (r2 + 2 * y * y) + 2 * d_.p2 * x * y;
      x = xd, y = yd;
    }
    *u = fx_ * x + cx_;
    *v = fy_ * y + cy_;
  }

  // Voxel centre: -1 not seen (behind, outside the image), 0 background, 1 silhouette.
  int test(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d c = R_ * p + t_;
    if (c.z() <= kMinDepth) return -1;
    const double x = c.x() / c.z(), y = c.y() / c.z();
    if (distorted_ && x * x + y * y > r2max_) return -1;
    double u, v;
    toPixel(x, y, &u, &v);
    const int i = static_cast<int>(std::floor(u + 0.5)), j = static_cast<int>(std::floor(v + 0.5));
    if (i < 0 || j < 0 || i >= w_ || j >= h_) return -1;
    return mask_[static_cast<size_t>(j) * w_ + i] != 0 ? 1 : 0;
  }

  Footprint footprint(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double margin) const {
    double nx0 = 1e300, nx1 = -1e300, ny0 = 1e300, ny1 = -1e300;
    int behind = 0;
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3d p((k & 1) ? hi.x() : lo.x(), (k & 2) ? hi.y() : lo.y(),
                              (k & 4) ? hi.z() : lo.z());
      const Eigen::Vector3d c = R_ * p + t_;
      if (c.z() <= kMinDepth) {
        ++behind;
        continue;
      }
      const double x = c.x() / c.z(), y = c.y() / c.z();
      nx0 = std::min(nx0, x), nx1 = std::max(nx1, x);
      ny0 = std::min(ny0, y), ny1 = std::max(ny1, y);
    }
    if (behind == 8) return Footprint::kNotSeen;  // a convex cell: wholly behind
    if (behind > 0) return Footprint::kMixed;     // straddles the camera plane
    // The perspective image of a convex cell is the hull of its corners' images: outside the
    // border's normalized box means outside the image.
    if (nx1 < nx0_ || nx0 > nx1_ || ny1 < ny0_ || ny0 > ny1_) return Footprint::kNotSeen;
    double u0, u1, v0, v1;
    if (!distorted_) {
      toPixel(nx0, ny0, &u0, &v0);
      toPixel(nx1, ny1, &u1, &v1);
    } else {
      if (std::max(nx0 * nx0, nx1 * nx1) + std::max(ny0 * ny0, ny1 * ny1) > r2max_)
        return Footprint::kMixed;  // reaches where the lens model is not trusted
      // A distorted rectangle's extremes lie on its edges: sample them.
      u0 = v0 = 1e300;
      u1 = v1 = -1e300;
      const int kSamples = 4;
      for (int a = 0; a <= kSamples; ++a) {
        const double s = static_cast<double>(a) / kSamples;
        const double xs = nx0 + s * (nx1 - nx0), ys = ny0 + s * (ny1 - ny0);
        const double pts[4][2] = {{xs, ny0}, {xs, ny1}, {nx0, ys}, {nx1, ys}};
        for (const auto& q : pts) {
          double u, v;
          toPixel(q[0], q[1], &u, &v);
          u0 = std::min(u0, u), u1 = std::max(u1, u);
          v0 = std::min(v0, v), v1 = std::max(v1, v);
        }
      }
    }
    const long i0 = static_cast<long>(std::floor(u0 - margin + 0.5));
    const long i1 = static_cast<long>(std::floor(u1 + margin + 0.5));
    const long j0 = static_cast<long>(std::floor(v0 - margin + 0.5));
    const long j1 = static_cast<long>(std::floor(v1 + margin + 0.5));
    const bool inside = i0 >= 0 && j0 >= 0 && i1 < w_ && j1 < h_;
    const long ci0 = std::max(0L, i0), ci1 = std::min<long>(w_ - 1, i1);
    const long cj0 = std::max(0L, j0), cj1 = std::min<long>(h_ - 1, j1);
    if (ci0 > ci1 || cj0 > cj1) return Footprint::kNotSeen;
    const uint32_t sum = sums_.count(ci0, ci1, cj0, cj1);
    const uint64_t area = static_cast<uint64_t>(ci1 - ci0 + 1) * (cj1 - cj0 + 1);
    if (sum == 0) return inside ? Footprint::kEmpty : Footprint::kMixed;
    if (sum == area) return inside ? Footprint::kFull : Footprint::kPartialFull;
    return Footprint::kMixed;
  }

 private:
  static constexpr double kMinDepth = 1e-6;
  int w_, h_;
  const uint8_t* mask_;
  Eigen::Matrix3d R_;
  Eigen::Vector3d t_;
  double fx_, fy_, cx_, cy_;
  Distortion d_;
  bool distorted_;
  double nx0_, nx1_, ny0_, ny1_, r2max_;
  SilhouetteSums sums_;
};

struct Lattice {
  double vs;
  Coord lo, hi;  // inclusive voxel index range whose centres lie in the box
};

Lattice makeLattice(const Eigen::AlignedBox3d& box, double vs, const std::string& where) {
  MUGEN_CHECK(vs > 0 && std::isfinite(vs), where, "voxel size must be positive, is " << vs);
  MUGEN_CHECK(!box.isEmpty() && box.min().allFinite() && box.max().allFinite(), where,
              "capture volume is empty or not finite");
  Lattice l{vs, {}, {}};
  for (int a = 0; a < 3; ++a) {
    l.lo[a] = static_cast<int>(std::ceil(box.min()[a] / vs));
    l.hi[a] = static_cast<int>(std::floor(box.max()[a] / vs));
    MUGEN_CHECK(l.hi[a] >= l.lo[a], where, "capture volume is thinner than one voxel");
  }
  const double n = double(l.hi.x() - l.lo.x() + 1) * (l.hi.y() - l.lo.y() + 1) *
                   (l.hi.z() - l.lo.z() + 1);
  MUGEN_CHECK(n < 1e11, where,
              "capture volume / voxel size gives " << n << " voxels; use a larger voxel size");
  return l;
}

std::vector<View> makeViews(const std::vector<Camera>& cameras, const std::vector<Mask>& masks) {
  MUGEN_CHECK(cameras.size() == masks.size(), "carve",
              cameras.size() << " cameras but " << masks.size() << " silhouettes");
  MUGEN_CHECK(!cameras.empty() && cameras.size() <= 64, "carve",
              "needs 1 to 64 cameras, has " << cameras.size());
  // Sizes checked in camera order first, so the error names the first bad camera.
  for (size_t i = 0; i < cameras.size(); ++i)
    MUGEN_CHECK(masks[i].width == cameras[i].width && masks[i].height == cameras[i].height,
                "camera " + cameras[i].name,
                "silhouette is " << masks[i].width << "x" << masks[i].height
                                 << ", camera image is " << cameras[i].width << "x"
                                 << cameras[i].height);
  std::vector<std::optional<View>> made(cameras.size());
  tbb::parallel_for(size_t{0}, cameras.size(), [&](size_t i) {
    made[i].emplace(cameras[i], masks[i], "camera " + cameras[i].name);
  });
  std::vector<View> views;
  views.reserve(cameras.size());
  for (auto& v : made) views.push_back(std::move(*v));
  return views;
}

struct Counters {
  size_t cells_tested = 0, cells_full = 0, cells_empty = 0, voxels_tested = 0;
};

class CoarseToFine {
 public:
  CoarseToFine(const std::vector<View>& views, const Lattice& lattice, const CarveParams& p)
      : views_(views), vs_(lattice.vs), min_views_(p.min_views), margin_(p.margin_px) {}

  void carve(const Coord& lo, const Coord& hi, uint64_t active, int full_views, BoolTree& tree,
             Accessor& acc, Counters& n) const {
    if (lo == hi) {
      ++n.voxels_tested;
      const Eigen::Vector3d p(lo.x() * vs_, lo.y() * vs_, lo.z() * vs_);
      int views = full_views;
      for (uint64_t bits = active; bits; bits &= bits - 1) {
        const int r = views_[__builtin_ctzll(bits)].test(p);
        if (r == 0) return;
        views += r;
      }
      if (views >= min_views_) acc.setValueOn(lo, true);
      return;
    }
    ++n.cells_tested;
    const Eigen::Vector3d wlo((lo.x() - 0.5) * vs_, (lo.y() - 0.5) * vs_, (lo.z() - 0.5) * vs_);
    const Eigen::Vector3d whi((hi.x() + 0.5) * vs_, (hi.y() + 0.5) * vs_, (hi.z() + 0.5) * vs_);
    uint64_t next = 0;
    int partial = 0;
    bool mixed = false;
    for (uint64_t bits = active; bits; bits &= bits - 1) {
      const int c = __builtin_ctzll(bits);
      switch (views_[c].footprint(wlo, whi, margin_)) {
        case Footprint::kNotSeen: break;
        case Footprint::kEmpty: ++n.cells_empty; return;
        case Footprint::kFull: ++full_views; break;
        case Footprint::kPartialFull:
          ++partial;
          next |= uint64_t{1} << c;
          break;
        case Footprint::kMixed:
          mixed = true;
          next |= uint64_t{1} << c;
          break;
      }
    }
    if (!mixed) {
      if (full_views >= min_views_) {
        ++n.cells_full;
        fill(lo, hi, tree, acc);
        return;
      }
      if (full_views + partial < min_views_) {
        ++n.cells_empty;
        return;
      }
    }
    Coord mid;
    for (int a = 0; a < 3; ++a) mid[a] = lo[a] + (hi[a] - lo[a]) / 2;
    for (int k = 0; k < 8; ++k) {
      Coord clo, chi;
      bool skip = false;
      for (int a = 0; a < 3; ++a) {
        const bool upper = (k >> a) & 1;
        if (upper && lo[a] == hi[a]) skip = true;  // this axis is not split
        clo[a] = upper ? mid[a] + 1 : lo[a];
        chi[a] = upper ? hi[a] : mid[a];
      }
      if (!skip) carve(clo, chi, next, full_views, tree, acc, n);
    }
  }

 private:
  static void fill(const Coord& lo, const Coord& hi, BoolTree& tree, Accessor& acc) {
    const openvdb::CoordBBox box(lo, hi);
    if (box.volume() <= 512) {
      for (auto it = box.begin(); it; ++it) acc.setValueOn(*it, true);
    } else {
      // Whole nodes become tiles; the accessor's cached nodes may be replaced.
      tree.sparseFill(box, true, true);
      acc.clear();
    }
  }

  const std::vector<View>& views_;
  double vs_;
  int min_views_;
  double margin_;
};

// Thread-local trees merged into one canonical tree: every active value a voxel (no tiles), so
// the grid's bytes do not depend on how the work was split.
HullGrid::Ptr mergeTrees(tbb::enumerable_thread_specific<BoolTree>& trees, double vs) {
  auto grid = HullGrid::create(false);
  for (auto& t : trees) grid->tree().topologyUnion(t);
  grid->tree().voxelizeActiveTiles();
  // topologyUnion copies only which voxels are active, not their values: mark every active
  // voxel inside (true), so that readers that look at values (the skeleton stage) see the hull.
  for (auto it = grid->tree().beginValueOn(); it; ++it) it.setValue(true);
  openvdb::tools::pruneInactive(grid->tree());
  grid->setTransform(openvdb::math::Transform::createLinearTransform(vs));
  grid->setName("hull");
  grid->setGridClass(openvdb::GRID_UNKNOWN);
  return grid;
}

uint64_t allCameras(size_t n) { return n == 64 ? ~uint64_t{0} : (uint64_t{1} << n) - 1; }

}  // namespace

HullGrid::Ptr carveHull(const std::vector<Camera>& cameras, const std::vector<Mask>& silhouettes,
                        const Eigen::AlignedBox3d& volume, const CarveParams& params,
                        CarveStats* stats) {
  openvdb::initialize();
  const Lattice lattice = makeLattice(volume, params.voxel_size, "carve");
  MUGEN_CHECK(params.coarse_cell >= 1, "carve.coarse_cell", "must be at least 1");
  const std::vector<View> views = makeViews(cameras, silhouettes);
  const CoarseToFine carver(views, lattice, params);

  std::vector<openvdb::CoordBBox> cells;
  const int s = params.coarse_cell;
  for (int z = lattice.lo.z(); z <= lattice.hi.z(); z += s)
    for (int y = lattice.lo.y(); y <= lattice.hi.y(); y += s)
      for (int x = lattice.lo.x(); x <= lattice.hi.x(); x += s)
        cells.emplace_back(Coord(x, y, z), Coord::minComponent(Coord(x + s - 1, y + s - 1, z + s - 1),
                                                               lattice.hi));

  tbb::enumerable_thread_specific<BoolTree> trees(false);
  tbb::combinable<Counters> counters;
  tbb::parallel_for(tbb::blocked_range<size_t>(0, cells.size()),
                    [&](const tbb::blocked_range<size_t>& r) {
                      BoolTree& tree = trees.local();
                      Accessor acc(tree);
                      Counters& n = counters.local();
                      for (size_t i = r.begin(); i < r.end(); ++i)
                        carver.carve(cells[i].min(), cells[i].max(), allCameras(views.size()), 0,
                                     tree, acc, n);
                    });
  auto grid = mergeTrees(trees, lattice.vs);
  if (stats) {
    *stats = {};
    counters.combine_each([&](const Counters& n) {
      stats->cells_tested += n.cells_tested;
      stats->cells_full += n.cells_full;
      stats->cells_empty += n.cells_empty;
      stats->voxels_tested += n.voxels_tested;
    });
    stats->voxels_kept = grid->activeVoxelCount();
    const Coord d = lattice.hi - lattice.lo + Coord(1);
    stats->lattice = Eigen::Vector3i(d.x(), d.y(), d.z());
  }
  return grid;
}

HullGrid::Ptr carveHullDense(const std::vector<Camera>& cameras,
                             const std::vector<Mask>& silhouettes,
                             const Eigen::AlignedBox3d& volume, const CarveParams& params,
                             CarveStats* stats) {
  openvdb::initialize();
  const Lattice l = makeLattice(volume, params.voxel_size, "carve");
  const std::vector<View> views = makeViews(cameras, silhouettes);
  tbb::enumerable_thread_specific<BoolTree> trees(false);
  tbb::parallel_for(tbb::blocked_range<int>(l.lo.z(), l.hi.z() + 1), [&](const tbb::blocked_range<int>& r) {
    BoolTree& tree = trees.local();
    Accessor acc(tree);
    for (int z = r.begin(); z < r.end(); ++z)
      for (int y = l.lo.y(); y <= l.hi.y(); ++y)
        for (int x = l.lo.x(); x <= l.hi.x(); ++x) {
          const Eigen::Vector3d p(x * l.vs, y * l.vs, z * l.vs);
          int seen = 0;
          bool carved = false;
          for (const View& v : views) {
            const int t = v.test(p);
            if (t == 0) {
              carved = true;
              break;
            }
            seen += t;
          }
          if (!carved && seen >= params.min_views) acc.setValueOn(Coord(x, y, z), true);
        }
  });
  auto grid = mergeTrees(trees, l.vs);
  if (stats) {
    *stats = {};
    const Coord d = l.hi - l.lo + Coord(1);
    stats->lattice = Eigen::Vector3i(d.x(), d.y(), d.z());
    stats->voxels_tested = static_cast<size_t>(d.x()) * d.y() * d.z();
    stats->cells_tested = stats->voxels_tested;
    stats->voxels_kept = grid->activeVoxelCount();
  }
  return grid;
}

Mask projectHull(const HullGrid& hull, const Camera& cam) {
  Mask out(cam.width, cam.height);
  cv::Mat m(cam.height, cam.width, CV_8UC1, out.data.data());
  const double vs = hull.voxelSize()[0];
  auto acc = hull.getConstAccessor();
  constexpr int kShift = 4;  // sub-pixel vertex precision for fillConvexPoly
  std::vector<cv::Point2f> corners(8);
  std::vector<cv::Point2f> poly;
  std::vector<cv::Point> ipoly;
  for (auto it = hull.cbeginValueOn(); it; ++it) {
    // Projecting a solid is projecting its boundary: interior voxels add nothing.
    openvdb::CoordBBox box;
    it.getBoundingBox(box);
    for (auto c = box.begin(); c; ++c) {
      const Coord ijk = *c;
      bool boundary = false;
      for (int a = 0; a < 3 && !boundary; ++a)
        for (int s = -1; s <= 1; s += 2) {
          Coord q = ijk;
          q[a] += s;
          if (!acc.isValueOn(q)) boundary = true;
        }
      if (!boundary) continue;
      bool ok = true;
      for (int k = 0; k < 8 && ok; ++k) {
        const Eigen::Vector3d p((ijk.x() + ((k & 1) ? 0.5 : -0.5)) * vs,
                                (ijk.y() + ((k & 2) ? 0.5 : -0.5)) * vs,
                                (ijk.z() + ((k & 4) ? 0.5 : -0.5)) * vs);
        Eigen::Vector2d px;
        ok = cam.project(p, &px);
        corners[k] = cv::Point2f(static_cast<float>(px.x()), static_cast<float>(px.y()));
      }
      if (!ok) continue;
      cv::convexHull(corners, poly);
      ipoly.resize(poly.size());
      for (size_t i = 0; i < poly.size(); ++i)
        ipoly[i] = cv::Point(static_cast<int>(std::lround(poly[i].x * (1 << kShift))),
                             static_cast<int>(std::lround(poly[i].y * (1 << kShift))));
      cv::fillConvexPoly(m, ipoly, cv::Scalar(255), cv::LINE_8, kShift);
    }
  }
  return out;
}

std::vector<uint8_t> hullToBytes(const HullGrid& hull) {
  openvdb::initialize();
  std::ostringstream os(std::ios::binary);
  openvdb::GridCPtrVec grids;
  grids.push_back(hull.copyGrid());
  openvdb::io::Stream(os).write(grids);
  const std::string s = os.str();
  return std::vector<uint8_t>(s.begin(), s.end());
}

HullGrid::Ptr hullFromBytes(const std::vector<uint8_t>& bytes, const std::string& where) {
  openvdb::initialize();
  MUGEN_CHECK(!bytes.empty(), where, "the frame has no voxel grid");
  try {
    std::istringstream is(std::string(bytes.begin(), bytes.end()), std::ios::binary);
    openvdb::io::Stream stream(is);
    openvdb::GridPtrVecPtr grids = stream.getGrids();
    for (const auto& g : *grids)
      if (auto b = openvdb::gridPtrCast<HullGrid>(g)) return b;
  } catch (const openvdb::Exception& e) {
    throw Error(where, std::string("corrupt OpenVDB stream: ") + e.what());
  }
  throw Error(where, "the OpenVDB stream holds no bool grid");
}

}  // namespace mugen::reconstruct
