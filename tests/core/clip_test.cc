#include "core/clip.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstring>
#include <thread>

#include "core/bytes.h"
#include "core/error.h"
#include "core/fileio.h"
#include "tests/core/core_fixtures.h"
#include "tests/support/test_support.h"

namespace mugen {
namespace {

using test::expectError;

using test::fileBytes;
using test::writeBytes;

ClipFrame makeFrame(int i) {
  ClipFrame f;
  f.mesh = test::makeCube({float(i), 0, 0}, 0.5f + 0.1f * float(i));
  if (i % 2 == 0) f.mesh.computeNormals();
  if (i % 3 != 1)
    for (size_t v = 0; v < f.mesh.vertexCount(); ++v)
      f.mesh.colors.push_back({uint8_t(i * 10 + v), uint8_t(200 - v), uint8_t(i)});
  f.skeleton = test::makeSkeletonY({0.1f * float(i), 0, 0});
  f.skeleton.valid = i != 4;
  if (i == 4) f.skeleton.parts.clear(), f.skeleton.nodes.clear();
  for (int k = 0; k < 37 * i; ++k) f.volume.push_back(uint8_t(k * 7 + i));
  f.timestamp = i / 30.0;
  f.source_frame = uint32_t(100 + i);
  return f;
}

void expectSameFrame(const ClipFrame& a, const ClipFrame& b, bool volume) {
  EXPECT_EQ(a.mesh.positions, b.mesh.positions);
  EXPECT_EQ(a.mesh.normals, b.mesh.normals);
  EXPECT_EQ(a.mesh.colors, b.mesh.colors);
  EXPECT_EQ(a.mesh.triangles, b.mesh.triangles);
  EXPECT_EQ(a.skeleton.valid, b.skeleton.valid);
  ASSERT_EQ(a.skeleton.nodes.size(), b.skeleton.nodes.size());
  for (size_t i = 0; i < a.skeleton.nodes.size(); ++i) {
    EXPECT_EQ(a.skeleton.nodes[i].position, b.skeleton.nodes[i].position);
    EXPECT_EQ(a.skeleton.nodes[i].kind, b.skeleton.nodes[i].kind);
  }
  ASSERT_EQ(a.skeleton.parts.size(), b.skeleton.parts.size());
  for (size_t i = 0; i < a.skeleton.parts.size(); ++i) {
    EXPECT_EQ(a.skeleton.parts[i].points, b.skeleton.parts[i].points);
    EXPECT_EQ(a.skeleton.parts[i].start_node, b.skeleton.parts[i].start_node);
    EXPECT_EQ(a.skeleton.parts[i].end_node, b.skeleton.parts[i].end_node);
    EXPECT_EQ(a.skeleton.parts[i].label, b.skeleton.parts[i].label);
  }
  if (volume) EXPECT_EQ(a.volume, b.volume);
  else EXPECT_TRUE(b.volume.empty());
  EXPECT_EQ(a.timestamp, b.timestamp);
  EXPECT_EQ(a.source_frame, b.source_frame);
}

void writeClip(const std::string& path, int frames, const std::string& name = "walk") {
  ClipWriter w(path, name, 29.97);
  for (int i = 0; i < frames; ++i) w.append(makeFrame(i));
  EXPECT_EQ(w.framesWritten(), uint32_t(frames));
  w.finish();
}

// The bytes of a three-frame clip, written as DIR/g.clip.
std::vector<uint8_t> goodClipBytes(const test::TempDir& dir) {
  writeClip(dir.str("g.clip"), 3);
  return fileBytes(dir.str("g.clip"));
}

// Reads everything a clip holds, volumes included, so every byte is checked.
void readAll(const std::string& path) {
  ClipReader r(path);
  for (uint32_t i = 0; i < r.frameCount(); ++i) {
    r.read(i, true);
    r.readSkeleton(i);
  }
}

using bytes::load;
using bytes::store;

// Offsets of a clip as docs/formats.md lays it out.
struct Layout {
  size_t header_size, index_offset, footer;
  std::vector<std::pair<uint64_t, uint64_t>> frames;
  explicit Layout(const std::vector<uint8_t>& b) {
    header_size = load<uint32_t>(b, 12);
    footer = b.size() - 24;
    index_offset = load<uint64_t>(b, footer);
    const uint32_t n = load<uint32_t>(b, index_offset + 4);
    for (uint32_t i = 0; i < n; ++i)
      frames.emplace_back(load<uint64_t>(b, index_offset + 8 + 16 * i),
                          load<uint64_t>(b, index_offset + 16 + 16 * i));
  }
  size_t mesh(int i) const { return frames[i].first + 64; }
};

void resealFrame(std::vector<uint8_t>& b, const Layout& l, int i) {
  const size_t f = l.frames[i].first;
  const uint64_t mesh_bytes = load<uint64_t>(b, f + 24), skel_bytes = load<uint64_t>(b, f + 32);
  store<uint32_t>(b, f + 48, crc32(b.data() + f + 64, mesh_bytes));
  store<uint32_t>(b, f + 52, crc32(b.data() + f + 64 + mesh_bytes, skel_bytes));
  store<uint32_t>(b, f + 60, crc32(b.data() + f, 60));
}

TEST(Clip, RoundTripRandomAccess) {
  test::TempDir dir;
  const std::string p = dir.str("walk.clip");
  writeClip(p, 6);
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path()), {}), 1)
      << "temporary file left behind";
  const ClipReader r(p);
  EXPECT_EQ(r.info().name, "walk");
  EXPECT_EQ(r.info().fps, 29.97);
  EXPECT_EQ(r.info().version, ClipWriter::kVersion);
  EXPECT_EQ(r.frameCount(), 6u);
  EXPECT_EQ(r.path(), p);
  for (uint32_t i : {5u, 0u, 3u, 1u, 4u, 2u, 5u}) {
    SCOPED_TRACE("frame " + std::to_string(i));
    expectSameFrame(makeFrame(int(i)), r.read(i, true), true);
    expectSameFrame(makeFrame(int(i)), r.read(i), false);
    const Skeleton s = r.readSkeleton(i);
    EXPECT_EQ(s.pointCount(), makeFrame(int(i)).skeleton.pointCount());
  }
  expectError([&] { r.read(6); }, {p, "frame 6", "out of range", "6 frames"});
  // The reader moves.
  ClipReader moved = ClipReader(p);
  EXPECT_EQ(moved.read(2).source_frame, 102u);
}

TEST(Clip, EmptyClipIsValid) {
  test::TempDir dir;
  writeClip(dir.str("e.clip"), 0, "");
  const ClipReader r(dir.str("e.clip"));
  EXPECT_EQ(r.frameCount(), 0u);
  EXPECT_EQ(r.info().name, "");
}

TEST(Clip, ConcurrentReadsAgree) {
  test::TempDir dir;
  const std::string p = dir.str("c.clip");
  writeClip(p, 6);
  const ClipReader r(p);
  std::vector<std::thread> threads;
  std::atomic<int> mismatches{0}, reads{0};
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&, t] {
      for (int rep = 0; rep < 20; ++rep)
        for (int k = 0; k < 6; ++k) {
          const uint32_t i = uint32_t((k + t + rep) % 6);
          const ClipFrame f = r.read(i, true);
          const ClipFrame e = makeFrame(int(i));
          if (f.mesh.positions != e.mesh.positions || f.volume != e.volume ||
              f.source_frame != e.source_frame)
            ++mismatches;
          ++reads;
        }
    });
  for (auto& th : threads) th.join();
  EXPECT_EQ(reads.load(), 480);
  EXPECT_EQ(mismatches.load(), 0);
}

TEST(Clip, UnfinishedWriterLeavesNoFile) {
  test::TempDir dir;
  const std::string p = dir.str("u.clip");
  {
    ClipWriter w(p, "u", 30);
    w.append(makeFrame(0));
  }
  EXPECT_FALSE(std::filesystem::exists(p));
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path()), {}), 0);
}

TEST(Clip, KilledWriterLeavesNoFileThatReadsAsComplete) {
  test::TempDir dir;
  const std::string p = dir.str("k.clip");
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ClipWriter w(p, "k", 30);
    for (int i = 0; i < 3; ++i) w.append(makeFrame(i));
    std::fflush(nullptr);
    ::_exit(0);  // dies without finish() and without destructors, as a killed process would
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_FALSE(std::filesystem::exists(p));
  // What it left under its temporary name does not read as a clip either.
  int temps = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) {
    ++temps;
    expectError([&] { ClipReader r(e.path().string()); }, {e.path().string(), "footer"});
  }
  EXPECT_EQ(temps, 1);
}

TEST(Clip, EveryTruncationIsAnErrorNamingFileAndOffset) {
  test::TempDir dir;
  const std::string cut = dir.str("cut.clip");
  const auto b = goodClipBytes(dir);
  for (size_t n = 0; n < b.size(); ++n) {
    writeBytes(cut, b, n);
    SCOPED_TRACE("truncated to " + std::to_string(n) + " of " + std::to_string(b.size()));
    expectError([&] { readAll(cut); }, {cut, "at offset"});
  }
}

TEST(Clip, EverySingleByteCorruptionIsDetected) {
  test::TempDir dir;
  const std::string bad = dir.str("bad.clip");
  const auto b = goodClipBytes(dir);
  for (size_t i = 0; i < b.size(); ++i) {
    auto c = b;
    c[i] ^= uint8_t(1u << (i % 8));
    writeBytes(bad, c);
    SCOPED_TRACE("byte " + std::to_string(i));
    expectError([&] { readAll(bad); }, {bad});
  }
}

TEST(Clip, ErrorsSayWhereAndWhy) {
  test::TempDir dir;
  const std::string p = dir.str("x.clip");
  const auto b = goodClipBytes(dir);
  const Layout l(b);

  auto c = b;
  c[0] = 'X';
  writeBytes(p, c);
  expectError([&] { ClipReader r(p); }, {p + " at offset 0", "wrong magic"});

  c = b;  // a version from the future, with a correct header checksum
  store<uint32_t>(c, 8, ClipWriter::kVersion + 1);
  store<uint32_t>(c, l.header_size - 4, crc32(c.data(), l.header_size - 4));
  writeBytes(p, c);
  expectError([&] { ClipReader r(p); }, {p + " at offset 8", "version 2", "not supported"});

  c = b;  // the footer points past the end of the file
  store<uint64_t>(c, l.footer, c.size() + 1000);
  store<uint32_t>(c, l.footer + 12, crc32(c.data() + l.footer, 12));
  writeBytes(p, c);
  expectError([&] { ClipReader r(p); }, {p, "at offset", "index offset", "past the end"});

  c = b;  // a position changed in frame 1's mesh
  c[l.mesh(1) + 20] ^= 0x40;
  writeBytes(p, c);
  expectError([&] { ClipReader(p).read(1); },
              {p + " at offset " + std::to_string(l.mesh(1)), "frame 1 mesh", "checksum mismatch"});
  EXPECT_NO_THROW(ClipReader(p).read(0));  // the other frames still read
  EXPECT_NO_THROW(ClipReader(p).readSkeleton(1));

  c = b;  // a triangle index out of range, with every checksum made consistent
  const uint32_t nv = load<uint32_t>(c, l.mesh(1));
  const uint64_t mesh_bytes = load<uint64_t>(c, l.frames[1].first + 24);
  store<uint32_t>(c, l.mesh(1) + mesh_bytes - 4, nv + 5);
  resealFrame(c, l, 1);
  writeBytes(p, c);
  expectError([&] { ClipReader(p).read(1); },
              {p + " frame 1", "triangle 11", std::to_string(nv + 5), "out of range"});

  c = b;  // a skeleton part naming a node that does not exist
  const size_t skel = l.mesh(2) + load<uint64_t>(c, l.frames[2].first + 24);
  const uint32_t nodes = load<uint32_t>(c, skel + 4);
  store<int32_t>(c, skel + 16 + 16 * nodes + 4, 42);  // part 0 end node
  resealFrame(c, l, 2);
  writeBytes(p, c);
  expectError([&] { ClipReader(p).readSkeleton(2); }, {p + " frame 2", "part 0", "end node 42"});

  c = b;  // a frame count in the mesh section too large for the section
  store<uint32_t>(c, l.mesh(0), 100000000);
  resealFrame(c, l, 0);
  writeBytes(p, c);
  expectError([&] { ClipReader(p).read(0); }, {p + " frame 0 at offset", "mesh positions"});

  expectError([&] { ClipReader r(dir.str("none.clip")); }, {"none.clip", "cannot open"});
}

TEST(Clip, WriterRejectsBadInput) {
  test::TempDir dir;
  const std::string p = dir.str("w.clip");
  expectError([&] { ClipWriter w(p, "x", 0); }, {p, "frame rate"});
  ClipWriter w(p, "x", 30);
  ClipFrame f = makeFrame(1);
  f.mesh.triangles[2][0] = 99;
  expectError([&] { w.append(f); }, {p + " frame 0", "triangle 2", "out of range"});
  f = makeFrame(1);
  f.skeleton.parts[0].start_node = 7;
  expectError([&] { w.append(f); }, {p + " frame 0", "part 0"});
  w.append(makeFrame(0));
  w.finish();
  expectError([&] { w.append(makeFrame(1)); }, {p, "after finish"});
  EXPECT_EQ(ClipReader(p).frameCount(), 1u);
}

}  // namespace
}  // namespace mugen
