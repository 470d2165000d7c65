// Lossless codecs for the frame payloads of a take (docs/formats.md, "Take", codec ids): a
// per-row prediction filter followed by a general-purpose compressor. The decoded bytes are
// exactly the image the camera delivered; a compressed payload carries the CRC-32 of those
// bytes, so a decode that goes wrong is caught, not passed on.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/image.h"

namespace mugen {

enum class FrameCodec : uint8_t { kRaw = 0, kZstd = 1, kLz4 = 2 };
// The prediction filter, per row: each sample minus its same-colour neighbour to the left
// (kLeft) or above (kUp), modulo 2^8 (2^16 for Mono16). Bayer neighbours are 2 samples away.
enum class FrameFilter : uint8_t { kNone = 0, kLeft = 1, kUp = 2 };

struct FrameEncoding {
  FrameCodec codec = FrameCodec::kRaw;
  FrameFilter filter = FrameFilter::kNone;
  int level = 1;  // the compressor's level (zstd 1..19; lz4 1 = fast, >1 = HC); not stored
  bool operator==(const FrameEncoding& o) const { return codec == o.codec && filter == o.filter; }
};

// "raw", "zstd", "zstd+left", "lz4+up", ...; parse accepts an optional ":LEVEL" ("zstd+left:3").
std::string frameEncodingName(const FrameEncoding& e);
bool parseFrameEncoding(const std::string& name, FrameEncoding* out);

// The default for takes: chosen by measurement (docs/capture.md, "Frame compression").
FrameEncoding defaultFrameEncoding();

// One frame's payload as it goes on disk. codec kRaw: bytes is empty and the image's own bytes
// are stored. raw_fallback: the take's codec was not applied because the compressor could
// not keep up (the record says so, see formats.md).
struct EncodedFrame {
  FrameEncoding encoding;
  std::vector<uint8_t> bytes;
  bool raw_fallback = false;
};

// Encodes img (width, height, format and data consistent). A payload that would not be smaller
// than the raw image is stored raw (returned with codec kRaw). Throws mugen::Error when the
// compressor fails.
EncodedFrame encodeFrame(const Image& img, const FrameEncoding& enc);

// Decodes a stored payload into img->data; img's width, height and format say what it must
// decode to. Throws mugen::Error(where, why) for an unknown codec or filter, a payload that does
// not decode to exactly the image's size, or a CRC mismatch of the decoded bytes.
void decodeFramePayload(FrameCodec codec, FrameFilter filter, const uint8_t* data, size_t n,
                        Image* img, const std::string& where);

// The filters on their own (the codec benchmark compares them under other compressors).
void applyFrameFilter(FrameFilter f, const Image& img, uint8_t* out);
void undoFrameFilter(FrameFilter f, int width, int height, PixelFormat format, uint8_t* data);

// Bytes before the compressed stream in a compressed payload: the decoded image's CRC-32.
constexpr size_t kCompressedPrefixBytes = 4;

}  // namespace mugen
