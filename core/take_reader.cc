// TakeReader: take.json, rig.json and the index checked against each other at open; frames
// read with pread (thread-safe) and checked by CRC before decoding.
#include "core/take.h"

#include <fcntl.h>

#include <cstdio>
#include <filesystem>

#include "core/error.h"
#include "core/fileio.h"
#include "core/posix_io.h"
#include "core/take_json.h"
#include "core/take_layout.h"
#include "core/take_png.h"

namespace fs = std::filesystem;

namespace mugen {

using namespace take_detail;
using namespace posix;


struct TakeReader::Impl {
  std::string dir;
  TakeInfo info;
  Rig rig;
  std::vector<Fd> fds;
  std::vector<uint64_t> sizes;
  std::vector<WalEntry> entries;  // entries[i].set_index == i
};

TakeReader::TakeReader(const std::string& dir) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.dir = dir;
  const std::string tj = takeJsonPath(dir);
  if (!fs::exists(tj)) {
    if (fs::exists(walPath(dir)))
      throw Error(tj, "missing: the recording did not finish; run `mugen-capture recover " + dir + "`");
    throw Error(dir, "not a take (no take.json)");
  }
  m.info = infoFromJson(readJsonFile(tj), tj);
  MUGEN_CHECK(m.info.status != "recording", tj + ": field \"status\"",
              "the take is still being recorded or its recorder was killed; run `mugen-capture "
              "recover " << dir << "`");
  MUGEN_CHECK(m.info.status == "complete" || m.info.status == "aborted" || m.info.status == "recovered",
              tj + ": field \"status\"", "unknown status \"" << m.info.status << "\"");
  const std::string rp = (fs::path(dir) / "rig.json").string();
  if (fs::exists(rp)) m.rig = Rig::load(rp);
  if (!m.rig.cameras.empty()) {
    for (const auto& c : m.info.cameras) {
      const Camera* rc = m.rig.find(c.name);
      MUGEN_CHECK(rc, rp, "the rig has no camera \"" << c.name << "\" that take.json lists");
      MUGEN_CHECK(rc->width == c.width && rc->height == c.height, rp + ": camera " + c.name,
                  "rig image size " << rc->width << "x" << rc->height << " differs from the take's "
                                    << c.width << "x" << c.height);
    }
  }
  const size_t n = m.info.cameras.size();
  for (size_t i = 0; i < n; ++i) {
    const auto& c = m.info.cameras[i];
    const std::string path = framesPath(dir, c.name);
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) throw Error("camera " + c.name + ": " + path, "cannot open: " + errnoText());
    m.fds.emplace_back(fd);
    m.sizes.push_back(fileSize(fd));
    uint8_t hdr[kFileHeaderSize];
    MUGEN_CHECK(readAt(fd, hdr, sizeof hdr, 0), atOffset(path, 0),
                "camera " << c.name << ": frame file is truncated (" << m.sizes.back()
                          << " bytes, header is " << kFileHeaderSize << ")");
    FileHeader fh;
    const std::string why = decodeFileHeader(hdr, &fh);
    MUGEN_CHECK(why.empty(), atOffset(path, 0), "camera " << c.name << ": " << why);
    MUGEN_CHECK(fh.name == c.name && fh.camera_index == i && fh.camera_count == n, atOffset(path, 12),
                "frame file belongs to camera \"" << fh.name << "\" (" << fh.camera_index << " of "
                                                  << fh.camera_count << "), take.json expects \""
                                                  << c.name << "\" (" << i << " of " << n << ")");
  }
  const std::string wp = walPath(dir);
  m.entries = readWal(wp, n, true);
  MUGEN_CHECK(m.entries.size() == m.info.frame_count, wp,
              "index has " << m.entries.size() << " frame sets, take.json says frame_count "
                           << m.info.frame_count);
  for (size_t s = 0; s < m.entries.size(); ++s) {
    const uint64_t off = kWalHeaderSize + s * walEntrySize(n);
    MUGEN_CHECK(m.entries[s].set_index == s, atOffset(wp, off),
                "entry " << s << " is for frame set " << m.entries[s].set_index
                         << ": frame sets must be dense");
    for (size_t i = 0; i < n; ++i) {
      const uint64_t o = m.entries[s].offsets[i];
      if (o == kMissing) continue;
      MUGEN_CHECK(o >= kFileHeaderSize && o + kRecordHeaderSize <= m.sizes[i], atOffset(wp, off + 16 + 8 * i),
                  "frame " << s << ", camera " << m.info.cameras[i].name << ": record offset " << o
                           << " is past the end of " << framesPath(dir, m.info.cameras[i].name)
                           << " (" << m.sizes[i] << " bytes)");
    }
  }
}

TakeReader::~TakeReader() = default;
TakeReader::TakeReader(TakeReader&&) noexcept = default;
TakeReader& TakeReader::operator=(TakeReader&&) noexcept = default;

const TakeInfo& TakeReader::info() const { return impl_->info; }
const Rig& TakeReader::rig() const { return impl_->rig; }
const std::string& TakeReader::dir() const { return impl_->dir; }

int TakeReader::cameraIndex(const std::string& name) const {
  for (size_t i = 0; i < impl_->info.cameras.size(); ++i)
    if (impl_->info.cameras[i].name == name) return static_cast<int>(i);
  return -1;
}

namespace {
// The stored payload of a record whose header decoded: its CRC, then the codec.
Image decodePayload(const RecordHeader& h, const uint8_t* payload, const std::string& where) {
  MUGEN_CHECK(crc32(payload, h.payload_size) == h.payload_crc, where,
              "payload checksum mismatch: the frame is corrupted");
  Image img;
  img.width = static_cast<int>(h.width);
  img.height = static_cast<int>(h.height);
  img.format = static_cast<PixelFormat>(h.format);
  decodeFramePayload(h.codec, h.filter, payload, h.payload_size, &img, where);
  return img;
}
}  // namespace

Image decodeFrameRecord(const uint8_t* data, size_t n, const std::string& where) {
  MUGEN_CHECK(n >= kRecordHeaderSize, where, "record of " << n << " bytes is shorter than its header");
  RecordHeader h;
  const std::string why = decodeRecordHeader(data, &h);
  MUGEN_CHECK(why.empty(), where, why);
  MUGEN_CHECK(h.payload_size == n - kRecordHeaderSize, where,
              "record header says " << h.payload_size << " payload bytes, " << n - kRecordHeaderSize << " follow");
  return decodePayload(h, data + kRecordHeaderSize, where);
}

std::optional<Image> TakeReader::readImage(uint32_t set_index, size_t camera) const {
  const Impl& m = *impl_;
  MUGEN_CHECK(set_index < m.entries.size(), m.dir,
              "frame " << set_index << " is past the end of the take (" << m.entries.size() << " frame sets)");
  MUGEN_CHECK(camera < m.info.cameras.size(), m.dir, "camera index " << camera << " out of range");
  const uint64_t off = m.entries[set_index].offsets[camera];
  if (off == kMissing) return std::nullopt;
  const auto& c = m.info.cameras[camera];
  const std::string path = framesPath(m.dir, c.name);
  const std::string where =
      atOffset(path, off) + ", camera " + c.name + ", frame " + std::to_string(set_index);
  uint8_t hb[kRecordHeaderSize];
  MUGEN_CHECK(readAt(m.fds[camera].get(), hb, sizeof hb, off), where, "record header is truncated");
  RecordHeader h;
  const std::string why = decodeRecordHeader(hb, &h);
  MUGEN_CHECK(why.empty(), where, why);
  MUGEN_CHECK(h.set_index == set_index, where,
              "record is for frame set " << h.set_index << ", the index says " << set_index);
  MUGEN_CHECK(static_cast<int>(h.width) == c.width && static_cast<int>(h.height) == c.height &&
                  h.format == static_cast<uint32_t>(c.format),
              where, "record is " << h.width << "x" << h.height << " "
                                  << pixelFormatName(static_cast<PixelFormat>(h.format))
                                  << ", take.json says " << c.width << "x" << c.height << " "
                                  << pixelFormatName(c.format));
  MUGEN_CHECK(off + kRecordHeaderSize + h.payload_size <= m.sizes[camera], where,
              "record payload of " << h.payload_size << " bytes runs past the end of the file ("
                                   << m.sizes[camera] << " bytes): truncated");
  std::vector<uint8_t> payload(h.payload_size);
  MUGEN_CHECK(readAt(m.fds[camera].get(), payload.data(), payload.size(), off + kRecordHeaderSize),
              where, "payload is truncated");
  return decodePayload(h, payload.data(), where);
}

double TakeReader::timestamp(uint32_t set_index) const {
  MUGEN_CHECK(set_index < impl_->entries.size(), impl_->dir,
              "frame " << set_index << " is past the end of the take (" << impl_->entries.size() << " frame sets)");
  return impl_->entries[set_index].timestamp;
}

std::vector<std::optional<Image>> TakeReader::readSet(uint32_t set_index) const {
  std::vector<std::optional<Image>> out;
  out.reserve(cameraCount());
  for (size_t i = 0; i < cameraCount(); ++i) out.push_back(readImage(set_index, i));
  return out;
}

std::optional<Image> TakeReader::background(size_t camera) const {
  const Impl& m = *impl_;
  MUGEN_CHECK(camera < m.info.cameras.size(), m.dir, "camera index " << camera << " out of range");
  const auto& c = m.info.cameras[camera];
  const std::string path = backgroundPath(m.dir, c.name);
  if (!fs::exists(path)) return std::nullopt;
  return decodePlatePng(readFileBytes(path), c, path + ", camera " + c.name);
}

std::string TakeReader::groundTruthMeshPath(uint32_t set_index) const {
  char name[64];
  std::snprintf(name, sizeof name, "frame_%06u.ply", set_index);
  return (fs::path(impl_->dir) / "ground_truth" / name).string();
}

std::string TakeReader::groundTruthJointsPath(uint32_t set_index) const {
  char name[64];
  std::snprintf(name, sizeof name, "frame_%06u.json", set_index);
  return (fs::path(impl_->dir) / "ground_truth" / name).string();
}

}  // namespace mugen
