#include "runtime/touch/surface_query.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>

#include <limits>
#include <vector>

namespace mugen::runtime::touch {

namespace {
using K = CGAL::Simple_cartesian<double>;
using Tri = K::Triangle_3;
using Iter = std::vector<Tri>::const_iterator;
using Primitive = CGAL::AABB_triangle_primitive<K, Iter>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, Primitive>>;
}  // namespace

struct SurfaceQuery::Impl {
  std::vector<Tri> triangles;
  Tree tree;
};

SurfaceQuery::SurfaceQuery(const Mesh& mesh) : impl_(std::make_unique<Impl>()) {
  const size_t nv = mesh.positions.size();
  impl_->triangles.reserve(mesh.triangles.size());
  auto pt = [&](uint32_t i) {
    const Eigen::Vector3f& p = mesh.positions[i];
    return K::Point_3(p.x(), p.y(), p.z());
  };
  for (const Triangle& t : mesh.triangles) {
    if (t[0] >= nv || t[1] >= nv || t[2] >= nv) continue;
    Tri tri(pt(t[0]), pt(t[1]), pt(t[2]));
    if (!tri.is_degenerate()) impl_->triangles.push_back(tri);
  }
  if (!impl_->triangles.empty()) {
    impl_->tree.insert(impl_->triangles.cbegin(), impl_->triangles.cend());
    impl_->tree.accelerate_distance_queries();
  }
}

SurfaceQuery::~SurfaceQuery() = default;

bool SurfaceQuery::empty() const { return impl_->triangles.empty(); }

double SurfaceQuery::distance(const Eigen::Vector3d& p, Eigen::Vector3d* closest) const {
  if (empty()) return std::numeric_limits<double>::infinity();
  const K::Point_3 q(p.x(), p.y(), p.z());
  const K::Point_3 c = impl_->tree.closest_point(q);
  if (closest) *closest = {c.x(), c.y(), c.z()};
  return std::sqrt(CGAL::squared_distance(q, c));
}

}  // namespace mugen::runtime::touch
