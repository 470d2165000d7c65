// The hull's surface: a closed triangle mesh wound counter-clockwise seen from outside, from the
// voxel grid through an OpenVDB level set and tools::volumeToMesh, cleaned of small spurious
// components and optionally smoothed without shrinking (Taubin lambda|mu).
#pragma once

#include <Eigen/Geometry>  // core/mesh.h needs AlignedBox3f

#include <vector>

#include "core/camera.h"
#include "core/mesh.h"
#include "preprocess/reconstruct/carve.h"
#include "preprocess/reconstruct/config.h"

namespace mugen::reconstruct {

struct SurfaceStats {
  size_t quads = 0;                 // from volumeToMesh
  int components_found = 0;
  int components_removed = 0;
  size_t triangles_removed = 0;
  size_t vertices = 0, triangles = 0;
  bool closed = false;
};

// An empty hull gives an empty mesh. Normals are computed; colours are left empty.
Mesh hullToMesh(const HullGrid& hull, const SurfaceParams& params, SurfaceStats* stats = nullptr);

// The voxels place the hull's surface only to within half a voxel of where the silhouette cones
// meet. Moves each vertex along its normal, by at most `reach` metres either way, onto that
// boundary: the point where it leaves the silhouette (bilinearly interpolated, so the boundary is
// sub-pixel) of some camera that sees it, found by bisection. A vertex whose normal line does not
// cross the boundary within reach (thin parts, whose far side is nearer than reach) stays where it
// is. Topology is untouched, so the mesh stays closed and one piece. Normals are recomputed.
// Returns how many vertices moved.
size_t refineToSilhouettes(Mesh* mesh, const std::vector<Camera>& cameras, const std::vector<Mask>& silhouettes,
                           double reach, int steps = 10);

// Keeps the components with at least `min_fraction` of the largest one's triangles and at least
// `min_triangles`; drops unreferenced vertices. Returns how many components were removed.
int removeSmallComponents(Mesh* mesh, double min_fraction, int min_triangles,
                          size_t* triangles_removed = nullptr);

// Taubin's lambda|mu smoothing with the umbrella operator: a shrinking step (lambda > 0) then an
// inflating one (mu < -lambda) per iteration, so the shape keeps its size.
void taubinSmooth(Mesh* mesh, int iterations, double lambda, double mu);

}  // namespace mugen::reconstruct
