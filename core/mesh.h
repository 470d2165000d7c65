// An indexed triangle mesh with per-vertex normals and RGB colours, and its PLY reader/writer.
// Triangles are wound counter-clockwise seen from outside (outward normals).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>  // AlignedBox3f
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace mugen {

using Rgb = std::array<uint8_t, 3>;
using Triangle = std::array<uint32_t, 3>;

struct Mesh {
  std::vector<Eigen::Vector3f> positions;
  std::vector<Eigen::Vector3f> normals;  // empty or one per vertex
  std::vector<Rgb> colors;               // empty or one per vertex
  std::vector<Triangle> triangles;

  size_t vertexCount() const { return positions.size(); }
  size_t triangleCount() const { return triangles.size(); }
  bool empty() const { return triangles.empty(); }

  void computeNormals();        // area-weighted vertex normals
  double area() const;          // m^2
  double signedVolume() const;  // m^3, positive for a closed outward-wound mesh
  // Every edge is shared by exactly two triangles, used once in each direction.
  bool isClosed() const;
  // Components connected through shared vertices; `labels` (optional) gets one per vertex,
  // numbered by each component's lowest vertex index; vertices on no triangle get -1 and are not
  // counted.
  int connectedComponents(std::vector<int>* labels = nullptr) const;
  Eigen::AlignedBox3f bounds() const;

  // Index out of range, non-finite position, or attribute arrays of the wrong length: throws
  // mugen::Error naming `where`, the element and the reason.
  void validate(const std::string& where) const;
};

enum class PlyFormat { kBinaryLittleEndian, kAscii };

// Reads vertex x y z [nx ny nz] [red green blue [alpha]] and face vertex_indices (triangles;
// polygons are fanned). Throws mugen::Error with file, offset or line, and the reason.
// Reads binary little- and big-endian and ASCII; other elements and properties are skipped;
// float colours (0..1) are scaled to 0..255. Layout as written: docs/formats.md.
Mesh readPly(const std::string& path);
// Writes vertex x y z (float), nx ny nz (when present), red green blue (uchar, when present), and
// face list uchar int vertex_indices, which MeshLab, Blender and assimp read. Atomic.
void writePly(const std::string& path, const Mesh& mesh,
              PlyFormat format = PlyFormat::kBinaryLittleEndian);

}  // namespace mugen
