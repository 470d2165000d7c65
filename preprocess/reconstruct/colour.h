// Vertex colours: each vertex takes its colour from the camera that sees it most frontally (the
// smallest angle between the vertex normal and the direction to the camera) among the cameras
// where it is not hidden by the reconstructed surface itself, as the reference method does;
// optionally blended with the second most frontal one. Visibility comes from a depth map per
// camera rasterized from the mesh on the CPU.
#pragma once

#include <vector>

#include "core/camera.h"
#include "core/image.h"
#include "core/mesh.h"
#include "preprocess/reconstruct/config.h"
#include "preprocess/reconstruct/mask.h"

namespace mugen::reconstruct {

// Camera-frame depth (z, metres) of the nearest surface per pixel, +inf where none; at `scale`
// times the camera's resolution (pixel centres at integer coordinates at either scale).
struct DepthMap {
  int width = 0, height = 0;
  double scale = 1;
  std::vector<float> depth;
  float at(int x, int y) const { return depth[static_cast<size_t>(y) * width + x]; }
};

DepthMap renderDepth(const Mesh& mesh, const Camera& camera, double scale);

// Whether the surface point `p` (on the mesh that made `depth`) is not hidden in that camera.
bool visibleIn(const DepthMap& depth, const Camera& camera, const Eigen::Vector3d& p,
               double tolerance);

struct ColourStats {
  size_t vertices = 0;
  size_t seen = 0;           // coloured from at least one camera
  size_t blended = 0;        // of those, from two
  size_t filled = 0;         // seen by none, coloured from their neighbours
  std::vector<size_t> chosen_per_camera;  // how often each camera was the best
};

// images[i] is cameras[i]'s RGB8 image. Needs the mesh's normals (computed when absent).
// voxel_size scales the visibility tolerance. Writes mesh->colors. With `silhouettes` (the masks
// the hull was carved from, one per camera), a sample closer than params.rim_px to the outline
// is taken that far inside instead (the outline's pixels mix in the background).
void colourMesh(Mesh* mesh, const std::vector<Camera>& cameras, const std::vector<Image>& images,
                const ColourParams& params, double voxel_size, ColourStats* stats = nullptr,
                const std::vector<Mask>* silhouettes = nullptr);

}  // namespace mugen::reconstruct
