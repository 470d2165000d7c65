// A take: the on-disk layout of one recording (real cameras, the virtual studio or an import).
//
//   TAKE_DIR/take.json              metadata, written when the take is finalized
//   TAKE_DIR/rig.json               the calibration the take was recorded with
//   TAKE_DIR/background/<cam>.png   background plate per camera (lossless)
//   TAKE_DIR/masks/<cam>/           silhouettes brought by an import (core/take_masks.h)
//   TAKE_DIR/frames/<cam>.frames    per-camera append-only frame records (raw or losslessly
//                                   compressed, take_codec.h)
//   TAKE_DIR/frames/index.wal       write-ahead index: frame set -> record offset per camera
//   TAKE_DIR/ground_truth/          virtual studio only: frame_NNNNNN.ply, frame_NNNNNN.json
//
// Byte layouts are in docs/formats.md. A take whose take.json is missing (the recorder was
// killed) is made readable again by recoverTake().
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/rig.h"
#include "core/take_codec.h"

namespace mugen {

struct TakeCamera {
  std::string name;    // matches the rig's camera name
  std::string serial;  // device serial / address / path; "sim:<name>" for the virtual studio
  int width = 0, height = 0;
  PixelFormat format = PixelFormat::kRgb8;
  uint64_t frames_recorded = 0;
  uint64_t dropped = 0;     // frames the camera or the stream lost
  uint64_t incomplete = 0;  // frame sets in which this camera's image is missing
  uint64_t raw_fallback = 0;  // frames stored raw because the compressor could not keep up
  bool masks = false;         // masks/<cam>/ holds a silhouette for every frame set
};

struct TakeInfo {
  uint32_t version = 1;
  std::string source;  // "sim", "aravis", "v4l2", "import"
  double fps = 30;
  uint32_t frame_count = 0;  // frame sets, complete or not
  std::vector<TakeCamera> cameras;
  std::vector<uint32_t> incomplete_sets;  // frame-set indices with at least one camera missing
  uint64_t dropped_sets = 0;              // frame sets lost entirely
  std::string status = "complete";        // "complete", "aborted" (error set), "recovered"
  std::string error;                      // why the take ended early, if it did
  bool has_ground_truth = false;
  std::string created;  // ISO 8601 UTC
  // The take's default frame codec (take_codec.h names: "raw", "zstd+left", ...). Each record
  // names its own codec; this is what the writer was asked for.
  std::string codec = "raw";
  uint64_t rawFallbackFrames() const {
    uint64_t n = 0;
    for (const auto& c : cameras) n += c.raw_fallback;
    return n;
  }
};

struct TakeWriterOptions {
  double fsync_interval_s = 0.5;  // bounded loss on a crash
  // fdatasync on a thread of its own instead of inside writeSet(), so a disk that is slower
  // for a while than the cameras never stalls the caller (the page cache takes the slack; a
  // killed process loses nothing written). A sync error ends the take at the next writeSet().
  bool background_sync = false;
  // How writeSet(images) stores frames; the take's "codec". Raw by default.
  FrameEncoding encoding;
};

class TakeWriter {
 public:
  // Creates TAKE_DIR (must not contain a take yet), writes rig.json, opens the frame files.
  TakeWriter(const std::string& dir, const Rig& rig, const TakeInfo& info,
             TakeWriterOptions options = {});
  ~TakeWriter();  // without finish(): flushes and closes, leaving a recoverable take
  TakeWriter(const TakeWriter&) = delete;
  TakeWriter& operator=(const TakeWriter&) = delete;

  // One frame set: images[i] is camera i's image (rig/info order) or nullopt when missing.
  // Throws mugen::Error on a write failure (everything written before stays readable).
  // Frames are encoded with options.encoding, cameras in parallel.
  void writeSet(uint32_t set_index, double timestamp,
                const std::vector<std::optional<Image>>& images);
  // The same with frames encoded by the caller: encoded[i] is stored for images[i] (kRaw:
  // images[i]'s bytes; raw_fallback counted). encoded.size() == images.size().
  void writeSet(uint32_t set_index, double timestamp, const std::vector<std::optional<Image>>& images,
                const std::vector<EncodedFrame>& encoded);
  void countDropped(size_t camera, uint64_t n);
  void writeBackground(size_t camera, const Image& plate);
  // Writes take.json (atomic). status "complete" or "aborted" with the error.
  void finish(const std::string& status = "complete", const std::string& error = "");

  const TakeInfo& info() const;
  const std::string& dir() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class TakeReader {
 public:
  explicit TakeReader(const std::string& dir);  // throws mugen::Error (file, field, why)
  ~TakeReader();
  TakeReader(TakeReader&&) noexcept;
  TakeReader& operator=(TakeReader&&) noexcept;

  const TakeInfo& info() const;
  const Rig& rig() const;
  const std::string& dir() const;
  uint32_t frameCount() const { return info().frame_count; }
  size_t cameraCount() const { return info().cameras.size(); }
  int cameraIndex(const std::string& name) const;  // -1 when absent

  // One synchronized frame set: one image per camera, nullopt where the camera is missing.
  // Thread-safe. Throws mugen::Error naming the frame and camera on a corrupt record.
  std::vector<std::optional<Image>> readSet(uint32_t set_index) const;
  std::optional<Image> readImage(uint32_t set_index, size_t camera) const;
  std::optional<Image> background(size_t camera) const;  // nullopt when not recorded
  double timestamp(uint32_t set_index) const;  // the set's time in the take, seconds

  std::string groundTruthMeshPath(uint32_t set_index) const;    // ground_truth/frame_N.ply
  std::string groundTruthJointsPath(uint32_t set_index) const;  // ground_truth/frame_N.json

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// One record as stored in a frame file (48-byte header and payload, docs/formats.md): checks
// both CRCs and decodes the image. Throws mugen::Error(where + offset in the record, why); never
// reads outside [data, data + n). The fuzzing harness drives this.
Image decodeFrameRecord(const uint8_t* data, size_t n, const std::string& where);

struct RecoverResult {
  uint32_t frame_sets = 0;
  uint64_t frames = 0;
  uint64_t discarded_bytes = 0;  // torn record tails dropped
};
// Rebuilds index.wal and take.json from the per-camera frame files after a crash.
RecoverResult recoverTake(const std::string& dir);

}  // namespace mugen
