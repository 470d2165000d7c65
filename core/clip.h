// A clip: one binary file holding a sequence of reconstructed frames (mesh with colours,
// skeleton, and optionally the frame's voxel grid as an opaque OpenVDB stream). Byte layout in
// docs/formats.md. Frames can be read in any order without reading the others; every frame has
// a CRC-32 checked on read. Writing streams frames to a temporary file; finish() writes the index
// and renames it into place, so a killed writer never leaves a file that reads as complete.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/mesh.h"
#include "core/skeleton.h"

namespace mugen {

struct ClipFrame {
  Mesh mesh;
  Skeleton skeleton;
  std::vector<uint8_t> volume;  // OpenVDB grid stream (io::Stream) or empty
  double timestamp = 0;         // seconds since the start of the take
  uint32_t source_frame = 0;    // frame index in the take it was reconstructed from
};

struct ClipInfo {
  std::string name;
  double fps = 30;
  uint32_t frame_count = 0;
  uint32_t version = 0;
};

class ClipWriter {
 public:
  static constexpr uint32_t kVersion = 1;
  ClipWriter(const std::string& path, const std::string& name, double fps);
  ~ClipWriter();  // without finish(): removes the temporary file
  ClipWriter(const ClipWriter&) = delete;
  ClipWriter& operator=(const ClipWriter&) = delete;

  void append(const ClipFrame& frame);
  uint32_t framesWritten() const;
  void finish();  // writes the index and footer, fsyncs, renames into place

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class ClipReader {
 public:
  explicit ClipReader(const std::string& path);  // reads header and index; throws mugen::Error
  ~ClipReader();
  ClipReader(ClipReader&&) noexcept;
  ClipReader& operator=(ClipReader&&) noexcept;

  const ClipInfo& info() const;
  uint32_t frameCount() const { return info().frame_count; }
  const std::string& path() const;
  // Reads frame i (checks the CRC). Thread-safe: each call opens its own read.
  ClipFrame read(uint32_t i, bool with_volume = false) const;
  Skeleton readSkeleton(uint32_t i) const;  // only the skeleton section

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace mugen
