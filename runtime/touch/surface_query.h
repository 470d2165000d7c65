// Distance from a point to a frame's surface: an AABB tree (CGAL) over the mesh's triangles,
// built once per content frame and queried every display frame. CGAL stays in the .cc.
#pragma once

#include <Eigen/Core>
#include <memory>

#include "core/mesh.h"

namespace mugen::runtime::touch {

class SurfaceQuery {
 public:
  explicit SurfaceQuery(const Mesh& mesh);  // content coordinates; degenerate triangles skipped
  ~SurfaceQuery();
  SurfaceQuery(const SurfaceQuery&) = delete;
  SurfaceQuery& operator=(const SurfaceQuery&) = delete;

  bool empty() const;
  // Unsigned distance to the nearest surface point (infinity for an empty mesh).
  double distance(const Eigen::Vector3d& p, Eigen::Vector3d* closest = nullptr) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace mugen::runtime::touch
