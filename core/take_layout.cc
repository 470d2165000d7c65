#include "core/take_layout.h"

#include <algorithm>
#include <cctype>
#include <filesystem>

#include "core/error.h"
#include "core/fileio.h"

namespace fs = std::filesystem;

namespace mugen::take_detail {

void encodeRecordHeader(const RecordHeader& h, uint8_t* b) {
  std::memset(b, 0, kRecordHeaderSize);
  bytes::store<uint32_t>(b + 0, kRecordMagic);
  bytes::store<uint32_t>(b + 4, h.set_index);
  bytes::store<double>(b + 8, h.timestamp);
  bytes::store<uint32_t>(b + 16, h.width);
  bytes::store<uint32_t>(b + 20, h.height);
  bytes::store<uint32_t>(b + 24, h.format);
  b[28] = static_cast<uint8_t>(h.codec);
  b[29] = static_cast<uint8_t>(h.filter);
  b[30] = h.flags;
  b[31] = 0;
  bytes::store<uint64_t>(b + 32, h.payload_size);
  bytes::store<uint32_t>(b + 40, h.payload_crc);
  bytes::store<uint32_t>(b + 44, crc32(b, 44));
}

std::string decodeRecordHeader(const uint8_t* b, RecordHeader* h) {
  if (bytes::load<uint32_t>(b) != kRecordMagic) return "bad record magic";
  if (bytes::load<uint32_t>(b + 44) != crc32(b, 44)) return "record header checksum mismatch";
  h->set_index = bytes::load<uint32_t>(b + 4);
  h->timestamp = bytes::load<double>(b + 8);
  h->width = bytes::load<uint32_t>(b + 16);
  h->height = bytes::load<uint32_t>(b + 20);
  h->format = bytes::load<uint32_t>(b + 24);
  h->payload_size = bytes::load<uint64_t>(b + 32);
  h->payload_crc = bytes::load<uint32_t>(b + 40);
  h->codec = static_cast<FrameCodec>(b[28]);
  h->filter = static_cast<FrameFilter>(b[29]);
  h->flags = b[30];
  if (b[28] > static_cast<uint8_t>(FrameCodec::kLz4)) return "unknown codec id " + std::to_string(b[28]);
  if (b[29] > static_cast<uint8_t>(FrameFilter::kUp)) return "unknown prediction filter id " + std::to_string(b[29]);
  if ((b[30] & ~kFlagRawFallback) != 0 || b[31] != 0)
    return "reserved record bytes 30..31 are " + std::to_string(b[30]) + ", " + std::to_string(b[31]);
  if (h->codec == FrameCodec::kRaw && h->filter != FrameFilter::kNone)
    return "a raw record has prediction filter id " + std::to_string(b[29]);
  if (h->payload_size > kMaxPayload) return "payload size " + std::to_string(h->payload_size) + " is implausible";
  const PixelFormat fmt = static_cast<PixelFormat>(h->format);
  if (bytesPerPixel(fmt) == 0) return "unknown pixel format " + std::to_string(h->format);
  const uint64_t raw = static_cast<uint64_t>(h->width) * h->height * bytesPerPixel(fmt);
  if (raw > kMaxPayload) return "image " + std::to_string(h->width) + "x" + std::to_string(h->height) + " is implausible";
  const std::string dims = std::to_string(h->width) + "x" + std::to_string(h->height) + " " + pixelFormatName(fmt);
  if (h->codec == FrameCodec::kRaw && raw != h->payload_size)
    return "payload size " + std::to_string(h->payload_size) + " does not match " + dims;
  // The writer stores a frame compressed only when that is smaller than raw.
  if (h->codec != FrameCodec::kRaw && (h->payload_size <= kCompressedPrefixBytes || h->payload_size >= raw))
    return "compressed payload size " + std::to_string(h->payload_size) + " is impossible for " + dims;
  return "";
}

void encodeFileHeader(const FileHeader& h, uint8_t* b) {
  std::memset(b, 0, kFileHeaderSize);
  std::memcpy(b, kFileMagic, 8);
  bytes::store<uint32_t>(b + 8, kFrameFileVersion);
  bytes::store<uint32_t>(b + 12, h.camera_index);
  bytes::store<uint32_t>(b + 16, h.camera_count);
  std::memcpy(b + 24, h.name.data(), std::min(h.name.size(), kNameBytes - 1));
  bytes::store<uint32_t>(b + 92, crc32(b, 92));
}

std::string decodeFileHeader(const uint8_t* b, FileHeader* h) {
  if (std::memcmp(b, kFileMagic, 8) != 0) return "not a mugen frame file (bad magic)";
  const uint32_t version = bytes::load<uint32_t>(b + 8);
  if (version > kFrameFileVersion)
    return "format version " + std::to_string(version) + " is newer than this reader (" +
           std::to_string(kFrameFileVersion) + ")";
  if (version == 0) return "format version 0 is invalid";
  if (bytes::load<uint32_t>(b + 92) != crc32(b, 92)) return "file header checksum mismatch";
  h->camera_index = bytes::load<uint32_t>(b + 12);
  h->camera_count = bytes::load<uint32_t>(b + 16);
  const char* name = reinterpret_cast<const char*>(b + 24);
  h->name.assign(name, strnlen(name, kNameBytes));
  return "";
}

void encodeWalEntry(const WalEntry& e, std::vector<uint8_t>* out) {
  const size_t base = out->size();
  out->resize(base + walEntrySize(e.offsets.size()));
  uint8_t* b = out->data() + base;
  bytes::store<uint32_t>(b, kEntryMagic);
  bytes::store<uint32_t>(b + 4, e.set_index);
  bytes::store<double>(b + 8, e.timestamp);
  for (size_t i = 0; i < e.offsets.size(); ++i) bytes::store<uint64_t>(b + 16 + 8 * i, e.offsets[i]);
  const size_t body = 16 + 8 * e.offsets.size();
  bytes::store<uint32_t>(b + body, crc32(b, body));
}

void encodeWalHeader(uint32_t cameras, uint8_t* b) {
  std::memcpy(b, kWalMagic, 8);
  bytes::store<uint32_t>(b + 8, kFormatVersion);
  bytes::store<uint32_t>(b + 12, cameras);
}

std::vector<WalEntry> readWal(const std::string& path, size_t cameras, bool strict,
                              uint64_t* valid_bytes) {
  std::vector<uint8_t> bytes = readFileBytes(path);
  MUGEN_CHECK(bytes.size() >= kWalHeaderSize, atOffset(path, 0),
              "index is truncated: " << bytes.size() << " bytes, the header alone is "
                                     << kWalHeaderSize);
  MUGEN_CHECK(std::memcmp(bytes.data(), kWalMagic, 8) == 0, atOffset(path, 0),
              "not a mugen frame index (bad magic)");
  const uint32_t version = bytes::load<uint32_t>(bytes.data() + 8);
  MUGEN_CHECK(version >= 1 && version <= kFormatVersion, atOffset(path, 8),
              "index version " << version << " is not supported");
  const uint32_t n_cams = bytes::load<uint32_t>(bytes.data() + 12);
  MUGEN_CHECK(n_cams == cameras, atOffset(path, 12),
              "index has " << n_cams << " cameras, take.json lists " << cameras);
  std::vector<WalEntry> entries;
  const size_t esize = walEntrySize(cameras);
  size_t off = kWalHeaderSize;
  while (off < bytes.size()) {
    const uint8_t* b = bytes.data() + off;
    std::string why;
    if (bytes.size() - off < esize)
      why = "truncated index entry (" + std::to_string(bytes.size() - off) + " of " +
            std::to_string(esize) + " bytes)";
    else if (bytes::load<uint32_t>(b) != kEntryMagic)
      why = "bad index entry magic";
    else if (bytes::load<uint32_t>(b + esize - 4) != crc32(b, esize - 4))
      why = "index entry checksum mismatch";
    if (!why.empty()) {
      if (strict) throw Error(atOffset(path, off), why + " (entry " + std::to_string(entries.size()) + ")");
      break;
    }
    WalEntry e;
    e.set_index = bytes::load<uint32_t>(b + 4);
    e.timestamp = bytes::load<double>(b + 8);
    e.offsets.resize(cameras);
    for (size_t i = 0; i < cameras; ++i) e.offsets[i] = bytes::load<uint64_t>(b + 16 + 8 * i);
    if (!entries.empty() && e.set_index <= entries.back().set_index) {
      if (strict)
        throw Error(atOffset(path, off), "frame set " + std::to_string(e.set_index) +
                                             " follows set " +
                                             std::to_string(entries.back().set_index) +
                                             ": the index must be increasing");
      break;
    }
    entries.push_back(std::move(e));
    off += esize;
  }
  if (valid_bytes) *valid_bytes = off;
  return entries;
}

std::string framesPath(const std::string& dir, const std::string& cam) {
  return (fs::path(dir) / "frames" / (cam + ".frames")).string();
}
std::string walPath(const std::string& dir) { return (fs::path(dir) / "frames" / "index.wal").string(); }
std::string takeJsonPath(const std::string& dir) { return (fs::path(dir) / "take.json").string(); }
std::string takeJsonReservePath(const std::string& dir) { return (fs::path(dir) / ".take.json.reserve").string(); }
std::string backgroundPath(const std::string& dir, const std::string& cam) {
  return (fs::path(dir) / "background" / (cam + ".png")).string();
}

bool validCameraName(const std::string& n) {
  if (n.empty() || n.size() >= kNameBytes || n == "." || n == "..") return false;
  return std::all_of(n.begin(), n.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.';
  });
}

}  // namespace mugen::take_detail
