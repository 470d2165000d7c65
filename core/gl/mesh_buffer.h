// A Mesh on the GPU: vertex buffers (position, normal, colour, uv) and an index buffer in one
// vertex array, with fixed attribute locations every mugen shader uses:
//   layout(location = 0) in vec3 a_position;
//   layout(location = 1) in vec3 a_normal;   // (0,0,1) when the mesh has none
//   layout(location = 2) in vec3 a_color;    // RGB in [0,1]; 0.8 grey when the mesh has none
//   layout(location = 3) in vec2 a_uv;       // (0,0) when no uvs are given
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>  // core/mesh.h uses AlignedBox3f
#include <cstddef>
#include <vector>

#include "core/mesh.h"

namespace mugen::gl {

constexpr int kAttribPosition = 0;
constexpr int kAttribNormal = 1;
constexpr int kAttribColor = 2;
constexpr int kAttribUv = 3;

class GpuMesh {
 public:
  GpuMesh();
  ~GpuMesh();
  GpuMesh(GpuMesh&& other) noexcept;
  GpuMesh& operator=(GpuMesh&& other) noexcept;
  GpuMesh(const GpuMesh&) = delete;
  GpuMesh& operator=(const GpuMesh&) = delete;

  // Vertices and triangles; may be called again every frame (buffers are re-specified).
  // Throws mugen::Error when attribute arrays do not match the vertex count or an index is out
  // of range.
  void upload(const Mesh& mesh, const std::vector<Eigen::Vector2f>* uvs = nullptr);
  // Only the vertex attributes (the triangles stay); the vertex count must not shrink below
  // what the triangles index.
  void uploadVertices(const Mesh& mesh, const std::vector<Eigen::Vector2f>* uvs = nullptr);
  // Only the triangles, e.g. reordered so that each material is one contiguous range.
  void uploadTriangles(const std::vector<Triangle>& triangles);

  void draw() const;  // every triangle
  void drawTriangles(size_t first, size_t count) const;
  size_t vertexCount() const { return vertex_count_; }
  size_t triangleCount() const { return triangle_count_; }

 private:
  unsigned int vao_ = 0;
  unsigned int vbo_[4] = {0, 0, 0, 0};
  unsigned int ebo_ = 0;
  size_t vertex_count_ = 0, triangle_count_ = 0;
};

}  // namespace mugen::gl
