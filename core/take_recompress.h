// Rewriting a finished take's frames with another codec (`mugen-capture recompress`): the new
// take is built beside the old one, every frame of it is decoded and compared byte for byte
// with the old, and only then do the two folders trade places (one atomic rename). A failure
// or a kill at any point leaves the original take as it was.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "core/take_codec.h"

namespace mugen {

struct RecompressResult {
  uint32_t frame_sets = 0;
  uint64_t frames = 0;
  uint64_t bytes_before = 0;  // frames/*.frames before and after
  uint64_t bytes_after = 0;
  uint64_t raw_payload_bytes = 0;  // what the frames decode to
  double seconds = 0;
};

// Throws mugen::Error naming the take, camera and frame when the take cannot be read, the
// rewrite fails, or a rewritten frame differs from the original. progress(done, total) after
// each frame set, writing then checking (total = 2 x frame sets).
RecompressResult recompressTake(const std::string& dir, const FrameEncoding& encoding,
                                const std::function<void(size_t, size_t)>& progress = {});

}  // namespace mugen
