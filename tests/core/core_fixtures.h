// Small meshes and skeletons shared by the core format tests, with known geometry.
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <initializer_list>

#include "core/error.h"
#include "core/mesh.h"
#include "core/skeleton.h"
#include "tests/support/test_support.h"

namespace mugen::test {

// Axis-aligned cube [lo, lo+size]^3, 8 vertices, 12 triangles wound outward.
inline Mesh makeCube(Eigen::Vector3f lo = Eigen::Vector3f::Zero(), float size = 1.f) {
  Mesh m;
  for (int i = 0; i < 8; ++i)
    m.positions.push_back(lo + size * Eigen::Vector3f(float(i & 1), float((i >> 1) & 1), float((i >> 2) & 1)));
  // Faces as quads (outward, counter-clockwise seen from outside), split into two triangles.
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    m.triangles.push_back({uint32_t(q[0]), uint32_t(q[1]), uint32_t(q[2])});
    m.triangles.push_back({uint32_t(q[0]), uint32_t(q[2]), uint32_t(q[3])});
  }
  return m;
}

// Regular octahedron of radius r at the origin: vertices on the axes, 8 outward faces.
inline Mesh makeOctahedron(float r = 1.f) {
  Mesh m;
  m.positions = {{r, 0, 0}, {-r, 0, 0}, {0, r, 0}, {0, -r, 0}, {0, 0, r}, {0, 0, -r}};
  const uint32_t px = 0, nx = 1, py = 2, ny = 3, pz = 4, nz = 5;
  m.triangles = {{px, py, pz}, {py, nx, pz}, {nx, ny, pz}, {ny, px, pz},
                 {py, px, nz}, {nx, py, nz}, {ny, nx, nz}, {px, ny, nz}};
  return m;
}

// A cube with normals and distinct colours per vertex.
inline Mesh makeColouredCube() {
  Mesh m = makeCube({-0.5f, -0.25f, 0.125f}, 0.75f);
  m.computeNormals();
  for (size_t i = 0; i < m.vertexCount(); ++i)
    m.colors.push_back({uint8_t(30 * i + 7), uint8_t(255 - 20 * i), uint8_t(i * i * 3)});
  return m;
}

// A "Y": one junction at the centre and three limbs ending in endpoints.
inline Skeleton makeSkeletonY(Eigen::Vector3f offset = Eigen::Vector3f::Zero()) {
  Skeleton s;
  s.nodes.push_back({offset + Eigen::Vector3f(0, 0, 1), SkeletonNode::Kind::kJunction});
  const Eigen::Vector3f ends[3] = {{0, 0, 0.1f}, {0.5f, 0, 1.5f}, {-0.5f, 0, 1.5f}};
  const char* labels[3] = {"legs", "right_arm", ""};
  for (int k = 0; k < 3; ++k) {
    s.nodes.push_back({offset + ends[k], SkeletonNode::Kind::kEndpoint});
    SkeletonPart p;
    p.start_node = 0;
    p.end_node = k + 1;
    p.label = labels[k];
    for (int i = 0; i <= 4; ++i)
      p.points.push_back(s.nodes[0].position + (s.nodes[k + 1].position - s.nodes[0].position) * (i / 4.f));
    p.points.back() = s.nodes[k + 1].position;  // exact end
    s.parts.push_back(p);
  }
  return s;
}

inline std::vector<uint8_t> fileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(in), {});
}

inline std::string fileText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// Replaces the file by a new one: rewriting it in place would make ext4 flush it to disk on
// every close (auto_da_alloc), which slows the every-byte tests down a hundredfold.
inline void writeBytes(const std::string& path, const std::vector<uint8_t>& b, size_t n) {
  std::filesystem::remove(path);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(b.data()), std::streamsize(n));
}
inline void writeBytes(const std::string& path, const std::vector<uint8_t>& b) {
  writeBytes(path, b, b.size());
}
inline void writeText(const std::string& path, const std::string& s) {
  std::filesystem::remove(path);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << s;
}

// Flips every byte of `text` in turn (XOR mask), writes it to `path` and calls load(): each
// either still loads or throws a mugen::Error naming `path`. Returns how many threw.
template <typename F>
int corruptEveryByte(const std::string& text, const std::string& path, char mask, F&& load) {
  int errors = 0;
  for (size_t i = 0; i < text.size(); ++i) {
    std::string c = text;
    c[i] = char(c[i] ^ mask);
    writeText(path, c);
    try {
      load();
    } catch (const Error& e) {
      ++errors;
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
  }
  return errors;
}

}  // namespace mugen::test
