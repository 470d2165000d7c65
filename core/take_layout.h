// The take's byte layouts (docs/formats.md, "Take"): frame-file header, record header and the
// write-ahead index, with the take's paths. Shared by the writer, the reader and recovery, and
// read by the follower of a growing take (preprocess/reconstruct/follow.cc) for the index's
// sizes; the rest of the project uses core/take.h.
#pragma once

#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "core/bytes.h"
#include "core/take_codec.h"

namespace mugen::take_detail {

inline constexpr char kFileMagic[8] = {'M', 'U', 'G', 'F', 'R', 'M', 'S', '1'};
inline constexpr char kWalMagic[8] = {'M', 'U', 'G', 'W', 'A', 'L', '0', '1'};
inline constexpr uint32_t kRecordMagic = 0x314D5246;  // "FRM1" little-endian
inline constexpr uint32_t kEntryMagic = 0x31544553;   // "SET1" little-endian
inline constexpr uint32_t kFormatVersion = 1;      // take.json
inline constexpr uint32_t kFrameFileVersion = 2;  // frame files: 2 adds the codec bytes to records
inline constexpr size_t kFileHeaderSize = 96;
inline constexpr size_t kRecordHeaderSize = 48;
inline constexpr size_t kWalHeaderSize = 16;
inline constexpr size_t kNameBytes = 64;
inline constexpr uint64_t kMissing = std::numeric_limits<uint64_t>::max();
// A record larger than this is corruption, not a camera: 16k x 16k x 3 bytes.
inline constexpr uint64_t kMaxPayload = 16384ull * 16384ull * 3ull;

inline size_t walEntrySize(size_t cameras) { return 20 + 8 * cameras; }

struct RecordHeader {
  uint32_t set_index = 0;
  double timestamp = 0;
  uint32_t width = 0, height = 0;
  uint32_t format = 0;
  uint64_t payload_size = 0;  // bytes stored (compressed or raw)
  uint32_t payload_crc = 0;   // CRC-32 of the stored bytes
  FrameCodec codec = FrameCodec::kRaw;
  FrameFilter filter = FrameFilter::kNone;
  uint8_t flags = 0;  // kFlagRawFallback
};
inline constexpr uint8_t kFlagRawFallback = 1;  // stored raw because the compressor could not keep up

void encodeRecordHeader(const RecordHeader& h, uint8_t* b);
// Returns the reason the header is invalid, or "" when it decodes.
std::string decodeRecordHeader(const uint8_t* b, RecordHeader* h);

struct FileHeader {
  uint32_t camera_index = 0, camera_count = 0;
  std::string name;
};

void encodeFileHeader(const FileHeader& h, uint8_t* b);
std::string decodeFileHeader(const uint8_t* b, FileHeader* h);

struct WalEntry {
  uint32_t set_index = 0;
  double timestamp = 0;
  std::vector<uint64_t> offsets;  // kMissing where the camera has no image
};

void encodeWalEntry(const WalEntry& e, std::vector<uint8_t>* out);
void encodeWalHeader(uint32_t cameras, uint8_t* b);
// Reads the WAL. strict: any defect is an Error; otherwise stops at the first bad entry and
// returns what came before it (recovery).
std::vector<WalEntry> readWal(const std::string& path, size_t cameras, bool strict,
                              uint64_t* valid_bytes = nullptr);

std::string framesPath(const std::string& dir, const std::string& cam);
std::string walPath(const std::string& dir);
std::string takeJsonPath(const std::string& dir);
// Space held while a take records so that finishing it can write take.json on a disk the frames
// filled: removed just before take.json is written (by finish() or by recovery).
std::string takeJsonReservePath(const std::string& dir);
constexpr uint64_t kTakeJsonReserveBytes = 1 << 20;
std::string backgroundPath(const std::string& dir, const std::string& cam);
// A camera name is a file name: letters, digits, '_', '-', '.', under 64 bytes.
bool validCameraName(const std::string& n);

}  // namespace mugen::take_detail
