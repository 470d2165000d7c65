// One mesh carried onto another along the interpolated skeleton, keeping its own connectivity
// (the reference method's Eq. 11-18, made robust for carved hulls; docs/transitions.md).
//
// Each vertex follows the nearest skeleton point it faces (Eq. 11-12) and rides that point's
// motion: the point's position, and the rotation that turns its tangent from the first step to
// the current one (a frame transported along the path, Eq. 14 with a twist that cannot flip; see
// the .cc for why the motion direction of Eq. 16 is not used). Its partner on the other mesh is
// the nearest vertex, among those that follow the same skeleton part, to where the vertex would be
// if it moved rigidly with its point. The resulting displacement field is smoothed over the mesh
// so that neighbours land together; the landing is not projected onto the other surface
// (docs/transitions.md says why). In-between positions blend the two ends in the point's moving
// frame (Eq. 17-18), and each vertex is moved by its neighbourhood's point motions blended over
// the mesh (as skinning blends bones), so that vertices following different points (an armpit:
// arm and trunk) do not pull apart on the way and a turning limb keeps its girth.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "core/mesh.h"

namespace mugen::transition {

class PointGrid;

// Every skeleton point's position and unit tangent at every step j = 0 .. f + 1 of a transition.
struct SkeletonPath {
  std::vector<std::vector<Eigen::Vector3f>> pos;      // [step][point]
  std::vector<std::vector<Eigen::Vector3f>> tangent;  // [step][point]
  std::vector<int> part;                              // part of each point
  std::vector<float> blend;                           // [step]: 0 at the first, 1 at the last

  size_t steps() const { return pos.size(); }
  size_t points() const { return part.size(); }
  SkeletonPath reversed() const;  // the same path walked from the last step to the first
};

// steps[j][k] is part k's polyline at step j, blend[j] its blend (rising from 0 to 1); every step
// has the same part sizes.
SkeletonPath makePath(const std::vector<std::vector<std::vector<Eigen::Vector3f>>>& steps,
                      const std::vector<float>& blend);

struct MorphOptions {
  int rounds = 4;                   // of finding partners and smoothing the field
  // Smoothing over the mesh is given as a reach in metres, so that it means the same on meshes
  // of any resolution: passes = (reach / the mesh's mean edge)^2 (1 cm hulls: 9 mm edges).
  float first_field_reach = 0.156f;  // of the displacement's smoothing in the first round (300 passes),
  float field_reach = 0.057f;        // ... in the last (40 passes; geometric in between)
  float path_reach = 0.11f;          // of the point motions' blend over the mesh (150 passes; see below)
  // In-between frames from the followed points' rigid motions blended over the mesh (each vertex
  // moved by the smoothed field of its neighbours' points' rotations and translations, as
  // skinning blends bones) instead of the departure from the straight blend smoothed (false): a
  // limb that turns keeps its girth half way. The reach is path_reach. A small gap remains at
  // the last step (the landing is not exactly the blended carry there); it is added in with the
  // blend so that the last step is the landing.
  bool blend_transforms = true;
  float grid_cell = 0.03f;   // metres, of the nearest-vertex grids
  // A part's pairing is trusted when its points move on average at most trust_ratio times their
  // mean distance to the other skeleton's nearest points, plus trust_margin metres; a point's,
  // when besides its tangent turns by at most max_turn radians.
  float trust_ratio = 2.0f;
  float trust_margin = 0.05f;
  float max_turn = 2.2f;
};

class OneWayMorph {
 public:
  // `from` and `to` need normals. `path.pos.front()` is from's skeleton, `.back()` to's.
  OneWayMorph(const Mesh& from, const Mesh& to, const SkeletonPath& path, const MorphOptions& options);

  // `from`'s vertices at step j (at the path's blend of that step): from's positions at j = 0,
  // the landing positions on `to` at the last step.
  std::vector<Eigen::Vector3f> positionsAt(size_t j) const;

  // The `to` vertex nearest each landing position (for colours).
  const std::vector<uint32_t>& partner() const { return partner_; }
  const std::vector<Eigen::Vector3f>& landing() const { return landing_; }
  // Vertices that faced no skeleton point (Eq. 12) and followed the nearest one instead.
  size_t unfacing() const { return unfacing_; }
  // Skeleton points whose pairing was trusted (the others' vertices take straight paths).
  size_t trustedPoints() const;

 private:
  std::vector<Eigen::Vector3f> start_;  // from's positions
  SkeletonPath path_;
  MorphOptions options_;
  std::vector<std::vector<uint32_t>> adjacency_;
  double edge_ = 0;  // from's mean edge length
  std::vector<int> follow_;
  std::vector<uint8_t> trusted_;                        // [point]
  std::vector<std::vector<Eigen::Vector3f>> origin_;   // [step][point]: the point's place
  std::vector<std::vector<Eigen::Quaternionf>> turn_;  // [step][point]: tangent at 0 -> at step
  std::vector<Eigen::Vector3f> landing_;
  std::vector<Eigen::Vector3f> landing_gap_;  // blend_transforms: landing minus the blended carry at the last step
  std::vector<uint32_t> partner_;
  size_t unfacing_ = 0;
  // blend_transforms: every vertex's position at step j before the landing gap is added.
  std::vector<Eigen::Vector3f> blendedCarry(size_t j) const;
  void trustPathPoints();  // fills trusted_, origin_ and turn_
  std::vector<Eigen::Vector3f> landOn(const Mesh& from, const Mesh& to, const PointGrid& to_grid,
                                      int field_passes) const;
};

// Eq. 11-12 for every vertex: the index of the nearest point it faces, or of the nearest point
// when it faces none (counted in *unfacing).
std::vector<int> followPoints(const Mesh& m, const std::vector<Eigen::Vector3f>& points, size_t* unfacing);

// Vertex-to-vertex adjacency through the triangles.
std::vector<std::vector<uint32_t>> vertexAdjacency(const Mesh& m);

// Passes of smoothOverMesh that reach about `reach` metres on a mesh of mean edge `edge`.
int smoothingPasses(double reach, double edge);

// `passes` of Laplacian smoothing (each value halfway to its neighbours' mean).
void smoothOverMesh(const std::vector<std::vector<uint32_t>>& adjacency, int passes,
                    std::vector<Eigen::Vector3f>* values);

}  // namespace mugen::transition
