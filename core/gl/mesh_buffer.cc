#include "core/gl/mesh_buffer.h"

#include "core/error.h"
#include "core/gl/gl.h"

namespace mugen::gl {

GpuMesh::GpuMesh() {
  glGenVertexArrays(1, &vao_);
  glGenBuffers(4, vbo_);
  glGenBuffers(1, &ebo_);
  glBindVertexArray(vao_);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ebo_);  // the element binding is vertex-array state
  glBindVertexArray(0);
}

GpuMesh::~GpuMesh() {
  if (vao_) glDeleteVertexArrays(1, &vao_);
  if (vbo_[0]) glDeleteBuffers(4, vbo_);
  if (ebo_) glDeleteBuffers(1, &ebo_);
}

GpuMesh::GpuMesh(GpuMesh&& o) noexcept { *this = std::move(o); }

GpuMesh& GpuMesh::operator=(GpuMesh&& o) noexcept {
  if (this != &o) {
    if (vao_) glDeleteVertexArrays(1, &vao_);
    if (vbo_[0]) glDeleteBuffers(4, vbo_);
    if (ebo_) glDeleteBuffers(1, &ebo_);
    vao_ = o.vao_;
    for (int i = 0; i < 4; ++i) vbo_[i] = o.vbo_[i], o.vbo_[i] = 0;
    ebo_ = o.ebo_;
    vertex_count_ = o.vertex_count_;
    triangle_count_ = o.triangle_count_;
    o.vao_ = 0;
    o.ebo_ = 0;
  }
  return *this;
}

void GpuMesh::upload(const Mesh& mesh, const std::vector<Eigen::Vector2f>* uvs) {
  vertex_count_ = 0;  // so that uploadTriangles checks against the new vertices
  uploadVertices(mesh, uvs);
  uploadTriangles(mesh.triangles);
}

void GpuMesh::uploadVertices(const Mesh& mesh, const std::vector<Eigen::Vector2f>* uvs) {
  const size_t n = mesh.positions.size();
  MUGEN_CHECK(mesh.normals.empty() || mesh.normals.size() == n, "mesh upload",
              mesh.normals.size() << " normals for " << n << " vertices");
  MUGEN_CHECK(mesh.colors.empty() || mesh.colors.size() == n, "mesh upload",
              mesh.colors.size() << " colours for " << n << " vertices");
  MUGEN_CHECK(!uvs || uvs->empty() || uvs->size() == n, "mesh upload",
              uvs->size() << " uvs for " << n << " vertices");
  MUGEN_CHECK(triangle_count_ == 0 || n >= vertex_count_, "mesh upload",
              "vertex count shrank from " << vertex_count_ << " to " << n
                                          << " under existing triangles");
  glBindVertexArray(vao_);
  auto attrib = [&](int loc, const void* data, size_t bytes, int comps, GLenum type,
                    bool normalized) {
    glBindBuffer(GL_ARRAY_BUFFER, vbo_[loc]);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(bytes), data, GL_DYNAMIC_DRAW);
    glVertexAttribPointer(loc, comps, type, normalized ? GL_TRUE : GL_FALSE, 0, nullptr);
    glEnableVertexAttribArray(loc);
  };
  // Eigen::Vector3f/2f are tightly packed floats without alignment padding.
  static_assert(sizeof(Eigen::Vector3f) == 12 && sizeof(Eigen::Vector2f) == 8 && sizeof(Rgb) == 3);
  attrib(kAttribPosition, mesh.positions.data(), n * 12, 3, GL_FLOAT, false);
  if (!mesh.normals.empty()) {
    attrib(kAttribNormal, mesh.normals.data(), n * 12, 3, GL_FLOAT, false);
  } else {
    glDisableVertexAttribArray(kAttribNormal);
    glVertexAttrib3f(kAttribNormal, 0, 0, 1);
  }
  if (!mesh.colors.empty()) {
    attrib(kAttribColor, mesh.colors.data(), n * 3, 3, GL_UNSIGNED_BYTE, true);
  } else {
    glDisableVertexAttribArray(kAttribColor);
    glVertexAttrib3f(kAttribColor, 0.8f, 0.8f, 0.8f);
  }
  if (uvs && !uvs->empty()) {
    attrib(kAttribUv, uvs->data(), n * 8, 2, GL_FLOAT, false);
  } else {
    glDisableVertexAttribArray(kAttribUv);
    glVertexAttrib2f(kAttribUv, 0, 0);
  }
  glBindVertexArray(0);
  glBindBuffer(GL_ARRAY_BUFFER, 0);
  vertex_count_ = n;
  checkError("mesh upload");
}

void GpuMesh::uploadTriangles(const std::vector<Triangle>& triangles) {
  for (size_t i = 0; i < triangles.size(); ++i)
    for (uint32_t v : triangles[i])
      MUGEN_CHECK(v < vertex_count_, "mesh upload",
                  "triangle " << i << " uses vertex " << v << " of " << vertex_count_);
  glBindVertexArray(vao_);
  static_assert(sizeof(Triangle) == 12);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(triangles.size() * 12),
               triangles.data(), GL_DYNAMIC_DRAW);
  glBindVertexArray(0);
  triangle_count_ = triangles.size();
  checkError("mesh upload (triangles)");
}

void GpuMesh::draw() const { drawTriangles(0, triangle_count_); }

void GpuMesh::drawTriangles(size_t first, size_t count) const {
  if (count == 0) return;
  MUGEN_CHECK(first + count <= triangle_count_, "mesh draw",
              "triangles " << first << "+" << count << " past " << triangle_count_);
  glBindVertexArray(vao_);
  glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(count * 3), GL_UNSIGNED_INT,
                 reinterpret_cast<const void*>(first * 12));
  glBindVertexArray(0);
}

}  // namespace mugen::gl
