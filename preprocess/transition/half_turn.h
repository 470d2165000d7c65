// Front or back: a person is nearly symmetric under a half turn, so two skeletons that match at a
// yaw also match, nearly as well, half a turn from it, and the skeletons alone cannot always say
// which alignment is right. The reconstructed surfaces can: feet point forward, a face is not the
// back of a head, a shirt's front is not its back. Each alignment is scored by how far the two
// coloured meshes lie apart once aligned (nearest vertices both ways: their distance and the
// difference of their chromaticity), and the nearer one wins.
#pragma once

#include <Eigen/Core>

#include "core/mesh.h"

namespace mugen::transition {

struct SurfaceDistanceOptions {
  int samples = 3000;  // vertices of each mesh compared (evenly over the vertex order)
  // Metres per unit of chromaticity difference (r, g, b over their sum, Euclidean): the colour's
  // weight against the geometry. Chromaticity, not brightness, because the cameras recorded the
  // studio's light: a take turned against another has its lit side elsewhere on the body.
  double colour_weight = 0.1;
};

struct SurfaceDistance {
  double geometry_m = 0;  // mean distance to the nearest vertex of the other mesh, both ways
  double chroma = 0;      // mean chromaticity difference to that vertex (0 where a mesh has no colours)
  double score = 0;       // geometry_m + colour_weight * chroma
};

// How far mesh `target`, brought into the source's coordinates by
// p_source = R_z(yaw) p_target + translation, lies from mesh `source`.
SurfaceDistance surfaceDistance(const Mesh& source, const Mesh& target, double yaw,
                                const Eigen::Vector3d& translation,
                                const SurfaceDistanceOptions& options = {});

}  // namespace mugen::transition
