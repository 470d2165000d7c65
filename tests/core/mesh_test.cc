#include "core/mesh.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "tests/core/core_fixtures.h"

namespace mugen {
namespace {

using test::expectError;

using test::makeCube;
using test::makeOctahedron;

// Runs f, expects a mugen::Error whose message contains every needle.
TEST(Mesh, CubeAreaVolumeClosed) {
  const Mesh m = makeCube({1, 2, 3}, 2.f);
  EXPECT_NEAR(m.area(), 24.0, 1e-9);
  EXPECT_NEAR(m.signedVolume(), 8.0, 1e-9);  // independent of where the cube sits
  EXPECT_TRUE(m.isClosed());
  EXPECT_EQ(m.connectedComponents(), 1);
  const auto b = m.bounds();
  EXPECT_TRUE(b.min().isApprox(Eigen::Vector3f(1, 2, 3)));
  EXPECT_TRUE(b.max().isApprox(Eigen::Vector3f(3, 4, 5)));
}

TEST(Mesh, OctahedronNormalsPointAlongAxes) {
  Mesh m = makeOctahedron(2.f);
  EXPECT_NEAR(m.signedVolume(), 4.0 / 3.0 * 8.0, 1e-6);
  EXPECT_NEAR(m.area(), 4.0 * std::sqrt(3.0) * 4.0, 1e-5);
  m.computeNormals();
  ASSERT_EQ(m.normals.size(), 6u);
  for (size_t i = 0; i < 6; ++i) {
    const Eigen::Vector3f expect = m.positions[i] / 2.f;
    EXPECT_LT((m.normals[i] - expect).norm(), 1e-6) << "vertex " << i;
  }
}

TEST(Mesh, AreaWeightedNormals) {
  // Two triangles meeting at vertex 0: a big one facing +Z and a small one facing +X. The normal
  // leans towards +Z in proportion to the areas (here 100:1).
  Mesh m;
  m.positions = {{0, 0, 0}, {10, 0, 0}, {0, 10, 0}, {0, 1, 0}, {0, 0, 1}};
  m.triangles = {{0, 1, 2}, {0, 3, 4}};
  m.computeNormals();
  const Eigen::Vector3f expect = Eigen::Vector3f(1, 0, 100).normalized();
  EXPECT_LT((m.normals[0] - expect).norm(), 1e-6);
  EXPECT_LT((m.normals[1] - Eigen::Vector3f::UnitZ()).norm(), 1e-6);
}

TEST(Mesh, InwardWindingGivesNegativeVolume) {
  Mesh m = makeCube();
  for (auto& t : m.triangles) std::swap(t[1], t[2]);
  EXPECT_NEAR(m.signedVolume(), -1.0, 1e-9);
  EXPECT_TRUE(m.isClosed());  // still closed: every edge used once each way
}

TEST(Mesh, OpenOrInconsistentMeshIsNotClosed) {
  Mesh hole = makeCube();
  hole.triangles.pop_back();
  EXPECT_FALSE(hole.isClosed());

  Mesh flipped = makeCube();
  std::swap(flipped.triangles[3][1], flipped.triangles[3][2]);  // one face wound the wrong way
  EXPECT_FALSE(flipped.isClosed());

  Mesh doubled = makeCube();
  doubled.triangles.push_back(doubled.triangles[0]);
  EXPECT_FALSE(doubled.isClosed());

  EXPECT_FALSE(Mesh{}.isClosed());
}

TEST(Mesh, ConnectedComponentsLabelsAndIgnoresUnusedVertices) {
  Mesh a = makeCube();
  const Mesh b = makeCube({5, 0, 0});
  // Interleave: b's triangles first, an unused vertex between the two cubes' vertices.
  Mesh m;
  m.positions = a.positions;
  m.positions.push_back({100, 100, 100});  // vertex 8: on no triangle
  for (const auto& p : b.positions) m.positions.push_back(p);
  for (auto t : b.triangles) m.triangles.push_back({t[0] + 9, t[1] + 9, t[2] + 9});
  for (auto t : a.triangles) m.triangles.push_back(t);
  std::vector<int> labels;
  EXPECT_EQ(m.connectedComponents(&labels), 2);
  ASSERT_EQ(labels.size(), 17u);
  for (int i = 0; i < 8; ++i) EXPECT_EQ(labels[i], 0);
  EXPECT_EQ(labels[8], -1);
  for (int i = 9; i < 17; ++i) EXPECT_EQ(labels[i], 1);
  EXPECT_TRUE(m.isClosed());
  EXPECT_NEAR(m.signedVolume(), 2.0, 1e-9);
}

TEST(Mesh, EmptyMesh) {
  const Mesh m;
  EXPECT_EQ(m.area(), 0);
  EXPECT_EQ(m.signedVolume(), 0);
  EXPECT_EQ(m.connectedComponents(), 0);
  EXPECT_TRUE(m.bounds().isEmpty());
  EXPECT_NO_THROW(m.validate("empty"));
}

TEST(Mesh, ValidateNamesElementAndReason) {
  Mesh m = makeCube();
  m.triangles[5][1] = 8;
  expectError([&] { m.validate("cube.ply"); }, {"cube.ply", "triangle 5", "8", "out of range"});

  m = makeCube();
  m.positions[3].y() = std::nanf("");
  expectError([&] { m.validate("cube.ply"); }, {"cube.ply", "vertex 3", "non-finite"});

  m = makeCube();
  m.normals.resize(7, Eigen::Vector3f::UnitZ());
  expectError([&] { m.validate("w"); }, {"7 normals", "8 vertices"});

  m = makeCube();
  m.colors.resize(9);
  expectError([&] { m.validate("w"); }, {"9 colours", "8 vertices"});

  m = makeCube();
  m.computeNormals();
  m.normals[2].x() = INFINITY;
  expectError([&] { m.validate("w"); }, {"vertex 2", "normal"});
}

}  // namespace
}  // namespace mugen
