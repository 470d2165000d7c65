// Small takes for the cluster tests: built-in motions recorded by the virtual studio through the
// 8-camera studio rig at a quarter of the image size, and clip comparison frame by frame.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include <Eigen/Geometry>  // core/mesh.h needs AlignedBox3f

#include "core/clip.h"
#include "core/fileio.h"
#include "core/skeleton.h"
#include "tests/support/test_support.h"

namespace mugen::test {

inline std::string preprocessBin() { return binDir() + "/preprocess/mugen-preprocess"; }

// Records `frames` frames of `motion` into `dir`; returns "" or the recorder's output.
inline std::string recordTake(const std::string& motion, int frames, const std::string& dir) {
  std::string log;
  const int rc = runCommand(binDir() + "/capture/mugen-capture record --backend sim --actor builtin --motion " + motion +
                                " --frames " + std::to_string(frames) + " --rig " + sourceDir() +
                                "/config/rig-studio8.json --image-scale 0.25 --samples 1 --out " + dir,
                            &log);
  return rc == 0 ? "" : "record " + motion + ": " + log;
}

// One frame's content as bytes: mesh (positions, normals, colours, triangles), skeleton, source
// frame and time; equal strings mean identical frames.
inline std::string frameBytes(const ClipFrame& f) {
  std::string s;
  auto put = [&](const void* p, size_t n) { s.append(static_cast<const char*>(p), n); };
  auto vec = [&](const auto& v) {
    const uint64_t n = v.size();
    put(&n, sizeof n);
    if (n) put(v.data(), n * sizeof v[0]);
  };
  vec(f.mesh.positions);
  vec(f.mesh.normals);
  vec(f.mesh.colors);
  vec(f.mesh.triangles);
  s += toJson(f.skeleton).dump();
  put(&f.source_frame, sizeof f.source_frame);
  put(&f.timestamp, sizeof f.timestamp);
  return s;
}

// Every frame of `got` identical to `want` (meshes, colours, skeletons), and the same header.
inline void expectSameClip(const std::string& want, const std::string& got) {
  const ClipReader a(want), b(got);
  ASSERT_EQ(a.frameCount(), b.frameCount()) << got;
  EXPECT_EQ(a.info().name, b.info().name) << got;
  EXPECT_EQ(a.info().fps, b.info().fps) << got;
  for (uint32_t i = 0; i < a.frameCount(); ++i) {
    const ClipFrame fa = a.read(i, true), fb = b.read(i, true);
    EXPECT_TRUE(frameBytes(fa) == frameBytes(fb)) << got << " frame " << i << " differs from " << want;
    EXPECT_EQ(fa.volume.size(), fb.volume.size()) << got << " frame " << i;
  }
}

}  // namespace mugen::test
