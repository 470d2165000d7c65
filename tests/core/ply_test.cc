#include <gtest/gtest.h>

#include <cstring>
#include <regex>
#include <sstream>

#include "core/error.h"
#include "core/mesh.h"
#include "tests/core/core_fixtures.h"
#include "tests/support/test_support.h"

namespace mugen {
namespace {

using test::expectError;

using test::fileBytes;
using test::makeColouredCube;
using test::writeBytes;
using test::writeText;

void expectSameMesh(const Mesh& a, const Mesh& b) {
  ASSERT_EQ(a.positions.size(), b.positions.size());
  ASSERT_EQ(a.normals.size(), b.normals.size());
  ASSERT_EQ(a.colors.size(), b.colors.size());
  ASSERT_EQ(a.triangles.size(), b.triangles.size());
  for (size_t i = 0; i < a.positions.size(); ++i) {
    EXPECT_EQ(a.positions[i], b.positions[i]) << "vertex " << i;  // floats round-trip exactly
    if (!a.normals.empty()) {
      EXPECT_EQ(a.normals[i], b.normals[i]) << "normal " << i;
    }
    if (!a.colors.empty()) {
      EXPECT_EQ(a.colors[i], b.colors[i]) << "colour " << i;
    }
  }
  EXPECT_EQ(a.triangles, b.triangles);
}

size_t headerEnd(const std::vector<uint8_t>& b) {
  const std::string s(b.begin(), b.end());
  return s.find("end_header\n") + std::strlen("end_header\n");
}

TEST(Ply, RoundTripBinaryAndAscii) {
  test::TempDir dir;
  Mesh coloured = makeColouredCube();
  coloured.positions[3] = {0.1f, 1e-7f, -12345.678f};  // values with no short decimal form
  Mesh plain = test::makeOctahedron(0.3f);
  for (const Mesh* m : {&coloured, &plain})
    for (PlyFormat f : {PlyFormat::kBinaryLittleEndian, PlyFormat::kAscii}) {
      const std::string path = dir.str("m.ply");
      writePly(path, *m, f);
      SCOPED_TRACE(f == PlyFormat::kAscii ? "ascii" : "binary");
      expectSameMesh(*m, readPly(path));
    }
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path()), {}), 1)
      << "a temporary file was left behind";
}

TEST(Ply, WrittenHeaderIsWhatMeshLabAndBlenderRead) {
  test::TempDir dir;
  writePly(dir.str("c.ply"), makeColouredCube(), PlyFormat::kBinaryLittleEndian);
  const auto b = fileBytes(dir.str("c.ply"));
  const std::string header(b.begin(), b.begin() + long(headerEnd(b)));
  EXPECT_EQ(header,
            "ply\nformat binary_little_endian 1.0\ncomment written by mugen\nelement vertex 8\n"
            "property float x\nproperty float y\nproperty float z\n"
            "property float nx\nproperty float ny\nproperty float nz\n"
            "property uchar red\nproperty uchar green\nproperty uchar blue\n"
            "element face 12\nproperty list uchar int vertex_indices\nend_header\n");
  EXPECT_EQ(b.size(), header.size() + 8 * 27 + 12 * 13);
}

TEST(Ply, ReadsForeignVariants) {
  test::TempDir dir;
  // CRLF header, comments, an alpha channel, float colours, a quad and a pentagon (fanned),
  // `vertex_index` with int counts, and an extra element and face property to skip.
  writeText(dir.str("a.ply"),
            "ply\r\nformat ascii 1.0\r\ncomment made by hand\r\nobj_info x\r\n"
            "element vertex 5\r\nproperty double x\r\nproperty double y\r\nproperty double z\r\n"
            "property float red\r\nproperty float green\r\nproperty float blue\r\n"
            "property float alpha\r\n"
            "element face 2\r\nproperty list int uint vertex_index\r\nproperty uchar flags\r\n"
            "element edge 1\r\nproperty int v1\r\nproperty list uchar float w\r\n"
            "end_header\r\n"
            "0 0 0 1 0 0 1\r\n1 0 0 0 1 0 1\r\n1 1 0 0 0 1 1\r\n0 1 0 0.5 0.5 0.5 1\r\n"
            "0.5 2 0 0 0 0 0\r\n"
            "4 0 1 2 3 7\r\n5 0 1 2 4 3 9\r\n"
            "0 2 1.5 2.5\r\n");
  const Mesh m = readPly(dir.str("a.ply"));
  ASSERT_EQ(m.vertexCount(), 5u);
  EXPECT_TRUE(m.normals.empty());
  ASSERT_EQ(m.colors.size(), 5u);
  EXPECT_EQ(m.colors[0], (Rgb{255, 0, 0}));
  EXPECT_EQ(m.colors[3], (Rgb{128, 128, 128}));
  const std::vector<Triangle> expect = {{0, 1, 2}, {0, 2, 3}, {0, 1, 2}, {0, 2, 4}, {0, 4, 3}};
  EXPECT_EQ(m.triangles, expect);
}

TEST(Ply, ReadsBinaryBigEndian) {
  test::TempDir dir;
  std::string s =
      "ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
      "element face 1\nproperty list uchar uint vertex_indices\nend_header\n";
  auto be = [&](const void* p, size_t n) {
    const auto* c = static_cast<const char*>(p);
    for (size_t i = n; i-- > 0;) s += c[i];
  };
  const float v[3][3] = {{1.5f, -2, 3}, {4, 5, 6.25f}, {-7, 8, 9}};
  for (int i = 0; i < 3; ++i) {
    for (float f : v[i]) be(&f, 4);
    s += char(10 * i), s += char(20 * i), s += char(200 + i);
  }
  s += char(3);
  for (uint32_t i : {2u, 0u, 1u}) be(&i, 4);
  writeText(dir.str("be.ply"), s);
  const Mesh m = readPly(dir.str("be.ply"));
  ASSERT_EQ(m.vertexCount(), 3u);
  EXPECT_EQ(m.positions[0], Eigen::Vector3f(1.5f, -2, 3));
  EXPECT_EQ(m.positions[1], Eigen::Vector3f(4, 5, 6.25f));
  EXPECT_EQ(m.colors[2], (Rgb{20, 40, 202}));
  EXPECT_EQ(m.triangles, (std::vector<Triangle>{{2, 0, 1}}));
}

TEST(Ply, EveryTruncationOfBinaryIsAnErrorNamingTheOffset) {
  test::TempDir dir;
  const std::string good = dir.str("good.ply"), cut = dir.str("cut.ply");
  writePly(good, makeColouredCube(), PlyFormat::kBinaryLittleEndian);
  const auto b = fileBytes(good);
  const size_t body = headerEnd(b);
  for (size_t n = 0; n < b.size(); ++n) {
    writeBytes(cut, b, n);
    SCOPED_TRACE("truncated to " + std::to_string(n) + " bytes");
    if (n == 0)
      expectError([&] { readPly(cut); }, {cut, "empty file"});
    else if (n < body)
      expectError([&] { readPly(cut); }, {cut, "line", "header"});
    else
      expectError([&] { readPly(cut); }, {cut, "at offset", "truncated"});
  }
}

TEST(Ply, EveryTruncationOfAsciiIsAnErrorNamingTheLine) {
  test::TempDir dir;
  const std::string good = dir.str("good.ply"), cut = dir.str("cut.ply");
  writePly(good, makeColouredCube(), PlyFormat::kAscii);
  const auto b = fileBytes(good);
  // Cutting the last number short leaves a shorter number: only cuts before it must fail.
  size_t last = b.size() - 1;
  while (b[last - 1] != ' ') --last;
  for (size_t n = 0; n < last; ++n) {
    writeBytes(cut, b, n);
    SCOPED_TRACE("truncated to " + std::to_string(n) + " bytes");
    expectError([&] { readPly(cut); }, {cut, "line"});
  }
}

TEST(Ply, CorruptedBytesNeverCrash) {
  test::TempDir dir;
  const std::string good = dir.str("good.ply"), bad = dir.str("bad.ply");
  for (PlyFormat f : {PlyFormat::kBinaryLittleEndian, PlyFormat::kAscii}) {
    writePly(good, makeColouredCube(), f);
    const auto b = fileBytes(good);
    int errors = 0;
    for (size_t i = 0; i < b.size(); ++i)
      for (uint8_t x : {uint8_t(0xFF), uint8_t(0x01)}) {
        auto c = b;
        c[i] ^= x;
        writeBytes(bad, c);
        try {
          const Mesh m = readPly(bad);
          m.validate("read back");  // whatever was read is a consistent mesh
        } catch (const Error& e) {
          ++errors;
          EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
        }
      }
    EXPECT_GT(errors, 0);
  }
}

TEST(Ply, InconsistentFilesNameWhereAndWhy) {
  test::TempDir dir;
  const std::string p = dir.str("x.ply");
  const std::string head =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
  writeText(p, head + "0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n");
  expectError([&] { readPly(p); }, {p + " line 13", "face 0", "3", "out of range"});
  writeText(p, head + "0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n");
  expectError([&] { readPly(p); }, {"line 13", "out of range"});
  writeText(p, head + "0 0 0\n1 0 0\n0 1 0\n2 0 1\n");
  expectError([&] { readPly(p); }, {"line 13", "face 0", "at least 3"});
  writeText(p, head + "0 0 0\n1 zero 0\n0 1 0\n3 0 1 2\n");
  expectError([&] { readPly(p); }, {"line 11", "vertex 1", "'y'", "not a number"});
  writeText(p, head + "0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n");
  expectError([&] { readPly(p); }, {p, "vertex 1", "non-finite"});
  writeText(p, head + "0 0 0\n1 0 0\n0 1 0\n3 0 1.5 2\n");
  expectError([&] { readPly(p); }, {"line 13", "not an integer"});
  writeText(p, "plyx\n");
  expectError([&] { readPly(p); }, {p + " line 1", "not a PLY file"});
  writeText(p, "");
  expectError([&] { readPly(p); }, {p, "empty"});
  writeText(p, "ply\nformat binary_middle_endian 1.0\nend_header\n");
  expectError([&] { readPly(p); }, {"line 2", "binary_middle_endian"});
  writeText(p, "ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\nend_header\n");
  expectError([&] { readPly(p); }, {"line 4", "unknown property type 'quad'"});
  writeText(p, "ply\nformat ascii 1.0\nelement vertex 1\nproperty float y\nend_header\n0\n");
  expectError([&] { readPly(p); }, {"x, y, z"});
  writeText(p, "ply\nformat ascii 1.0\nelement vertex -4\nend_header\n");
  expectError([&] { readPly(p); }, {"line 3", "-4"});
  expectError([&] { readPly(dir.str("missing.ply")); }, {"missing.ply", "cannot open"});

  // A binary face index out of range names its byte offset.
  writePly(p, makeColouredCube(), PlyFormat::kBinaryLittleEndian);
  auto b = fileBytes(p);
  const size_t last = b.size() - 4;
  const int32_t big = 99;
  std::memcpy(b.data() + last, &big, 4);
  writeBytes(p, b);
  expectError([&] { readPly(p); },
              {p + " at offset " + std::to_string(last), "face 11", "99", "out of range"});

  // A binary vertex count far beyond the file must fail on the data, not on allocation.
  writePly(p, makeColouredCube(), PlyFormat::kBinaryLittleEndian);
  std::string s = test::fileText(p);
  s.replace(s.find("element vertex 8"), 16, "element vertex 4000000000");
  writeText(p, s);
  expectError([&] { readPly(p); }, {"at offset", "truncated"});
}

// ---- independent reader: assimp -------------------------------------------------------------

bool haveAssimp() { return test::runCommand("command -v assimp >/dev/null") == 0; }

long infoCount(const std::string& info, const std::string& key) {
  std::smatch m;
  if (!std::regex_search(info, m, std::regex(key + ":\\s+(\\d+)"))) return -1;
  return std::stol(m[1]);
}

TEST(Ply, AssimpReadsWhatMugenWrites) {
  if (!haveAssimp()) GTEST_SKIP() << "assimp (Debian package assimp-utils) is not installed";
  test::TempDir dir;
  // Two closed shapes so faces, vertices and colours are not trivially few.
  Mesh m = makeColouredCube();
  const Mesh o = test::makeOctahedron(0.4f);
  const uint32_t base = uint32_t(m.vertexCount());
  for (size_t i = 0; i < o.vertexCount(); ++i) {
    m.positions.push_back(o.positions[i] + Eigen::Vector3f(2, 0, 0));
    m.colors.push_back({uint8_t(i * 40), uint8_t(1 + i), uint8_t(250 - i * 7)});
  }
  for (auto t : o.triangles) m.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
  m.computeNormals();

  for (PlyFormat f : {PlyFormat::kBinaryLittleEndian, PlyFormat::kAscii}) {
    const bool ascii = f == PlyFormat::kAscii;
    SCOPED_TRACE(ascii ? "ascii" : "binary");
    const std::string in = dir.str(ascii ? "a.ply" : "b.ply");
    writePly(in, m, f);
    std::string info;
    ASSERT_EQ(test::runCommand("assimp info '" + in + "'", &info), 0) << info;
    EXPECT_EQ(infoCount(info, "Vertices"), long(m.vertexCount())) << info;
    EXPECT_EQ(infoCount(info, "Faces"), long(m.triangleCount())) << info;
    EXPECT_NE(info.find("triangles"), std::string::npos) << info;

    // Colours: assimp's own PLY exporter writes what assimp's importer understood (ASCII, uchar
    // red green blue alpha per vertex). Compare vertex by vertex.
    const std::string out = dir.str(ascii ? "a_assimp.ply" : "b_assimp.ply");
    std::string log;
    ASSERT_EQ(test::runCommand("assimp export '" + in + "' '" + out + "'", &log), 0) << log;
    std::istringstream text(test::fileText(out));
    std::vector<std::string> props;
    long nv = -1, nf = -1;
    std::string line;
    std::string current;
    while (std::getline(text, line) && line != "end_header") {
      std::istringstream w(line);
      std::string k, a, b;
      w >> k >> a >> b;
      if (k == "element") {
        current = a;
        (a == "vertex" ? nv : nf) = std::stol(b);
      }
      if (k == "property" && current == "vertex") props.push_back(line.substr(line.rfind(' ') + 1));
    }
    ASSERT_EQ(nv, long(m.vertexCount()));
    ASSERT_EQ(nf, long(m.triangleCount()));
    auto col = [&](const std::string& n) { return int(std::find(props.begin(), props.end(), n) - props.begin()); };
    const int ix = col("x"), ir = col("red"), ig = col("green"), ib = col("blue");
    ASSERT_LT(ir, int(props.size())) << "assimp saw no vertex colours";
    for (long i = 0; i < nv; ++i) {
      ASSERT_TRUE(std::getline(text, line));
      std::istringstream w(line);
      std::vector<double> vals(props.size());
      for (auto& v : vals) w >> v;
      EXPECT_NEAR(vals[ix], m.positions[i].x(), 1e-5) << "vertex " << i;
      EXPECT_EQ((Rgb{uint8_t(vals[ir]), uint8_t(vals[ig]), uint8_t(vals[ib])}), m.colors[i])
          << "vertex " << i;
    }
  }
}

}  // namespace
}  // namespace mugen
