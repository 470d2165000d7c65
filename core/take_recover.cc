// recoverTake: a take whose recorder was killed made readable again from its frame files.
#include "core/take.h"

#include <fcntl.h>
#include <unistd.h>

#include <filesystem>
#include <map>
#include <set>

#include "core/error.h"
#include "core/fileio.h"
#include "core/posix_io.h"
#include "core/take_json.h"
#include "core/take_layout.h"

namespace fs = std::filesystem;

namespace mugen {

using namespace take_detail;
using namespace posix;

namespace {

// take.json is missing or damaged: the frame files name their cameras, and each one's first
// record gives the image size and format.
TakeInfo camerasFromFrameFiles(const std::string& dir) {
  std::map<uint32_t, TakeCamera> by_index;
  uint32_t count = 0;
  for (const auto& e : fs::directory_iterator(fs::path(dir) / "frames")) {
    if (e.path().extension() != ".frames") continue;
    const std::string path = e.path().string();
    Fd fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC));
    uint8_t hdr[kFileHeaderSize];
    if (fd.get() < 0 || !readAt(fd.get(), hdr, sizeof hdr, 0)) continue;
    FileHeader fh;
    if (!decodeFileHeader(hdr, &fh).empty()) continue;
    MUGEN_CHECK(fh.name == e.path().stem().string(), atOffset(path, 24),
                "frame file names camera \"" << fh.name << "\"");
    count = std::max(count, fh.camera_count);
    TakeCamera cam;
    cam.name = fh.name;
    uint8_t rb[kRecordHeaderSize];
    RecordHeader rh;
    if (readAt(fd.get(), rb, sizeof rb, kFileHeaderSize) && decodeRecordHeader(rb, &rh).empty()) {
      cam.width = static_cast<int>(rh.width);
      cam.height = static_cast<int>(rh.height);
      cam.format = static_cast<PixelFormat>(rh.format);
    }
    by_index[fh.camera_index] = cam;
  }
  MUGEN_CHECK(!by_index.empty() && by_index.size() == count, dir + "/frames",
              "cannot rebuild the camera list: found " << by_index.size()
                                                        << " readable frame files for "
                                                        << count << " cameras and no take.json");
  TakeInfo info;
  for (auto& [i, c] : by_index) {
    MUGEN_CHECK(c.width > 0, framesPath(dir, c.name),
                "camera " << c.name << " has no readable record to tell its image size");
    info.cameras.push_back(c);
  }
  info.source = "unknown";
  info.created = nowIso8601();
  return info;
}

// The valid records of one camera's frame file.
struct CameraRecords {
  std::map<uint32_t, std::pair<uint64_t, double>> records;  // set -> (offset, timestamp)
  std::set<uint32_t> fallbacks;                              // records flagged as raw fallback
};

// Scans one frame file, keeping the valid prefix of records and cutting the torn tail off.
// The first compressed record's codec goes to *seen_codec when that is still empty.
CameraRecords scanFrameFile(const std::string& dir, const TakeCamera& c, std::string* seen_codec,
                            RecoverResult* result) {
  CameraRecords out;
  const std::string path = framesPath(dir, c.name);
  Fd fd(::open(path.c_str(), O_RDWR | O_CLOEXEC));
  if (fd.get() < 0) throw Error("camera " + c.name + ": " + path, "cannot open: " + errnoText());
  const uint64_t size = fileSize(fd.get());
  uint8_t hdr[kFileHeaderSize];
  MUGEN_CHECK(readAt(fd.get(), hdr, sizeof hdr, 0), atOffset(path, 0),
              "camera " << c.name << ": frame file header is truncated");
  FileHeader fh;
  const std::string why = decodeFileHeader(hdr, &fh);
  MUGEN_CHECK(why.empty(), atOffset(path, 0), "camera " << c.name << ": " << why);
  uint64_t off = kFileHeaderSize;
  std::vector<uint8_t> payload;
  int64_t last = -1;
  while (off + kRecordHeaderSize <= size) {
    uint8_t rb[kRecordHeaderSize];
    RecordHeader h;
    if (!readAt(fd.get(), rb, sizeof rb, off) || !decodeRecordHeader(rb, &h).empty()) break;
    if (static_cast<int>(h.width) != c.width || static_cast<int>(h.height) != c.height ||
        h.format != static_cast<uint32_t>(c.format))
      break;
    if (static_cast<int64_t>(h.set_index) <= last) break;
    if (off + kRecordHeaderSize + h.payload_size > size) break;
    payload.resize(h.payload_size);
    if (!readAt(fd.get(), payload.data(), payload.size(), off + kRecordHeaderSize)) break;
    if (crc32(payload.data(), payload.size()) != h.payload_crc) break;
    out.records[h.set_index] = {off, h.timestamp};
    if (h.flags & kFlagRawFallback) out.fallbacks.insert(h.set_index);
    if (h.codec != FrameCodec::kRaw && seen_codec->empty()) *seen_codec = frameEncodingName({h.codec, h.filter});
    last = h.set_index;
    off += kRecordHeaderSize + h.payload_size;
  }
  if (off < size) {
    result->discarded_bytes += size - off;
    if (::ftruncate(fd.get(), static_cast<off_t>(off)) != 0)
      throw Error(path, "cannot cut the torn tail: " + errnoText());
  }
  result->frames += out.records.size();
  return out;
}

// The valid prefix of the old index tells which sets the recorder had committed, including
// sets with no image at all: sets [0, result) were committed.
uint32_t committedSets(const std::string& wp, const std::vector<CameraRecords>& cams) {
  uint32_t committed = 0;
  if (!fs::exists(wp)) return 0;
  try {
    for (const auto& e : readWal(wp, cams.size(), false)) {
      bool ok = true;
      for (size_t i = 0; i < cams.size() && ok; ++i)
        if (e.offsets[i] != kMissing) {
          auto it = cams[i].records.find(e.set_index);
          ok = it != cams[i].records.end() && it->second.first == e.offsets[i];
        }
      if (!ok) break;
      committed = e.set_index + 1;
    }
  } catch (const Error&) {
    // An unreadable index is rebuilt from the frame files alone.
  }
  return committed;
}

// Sets past the committed index: the recorder writes one set at a time, so only the newest
// set can have been cut mid-write. Earlier ones that lack a camera really lacked it; the
// newest is kept only when every camera's record made it.
uint32_t recoveredFrameCount(uint32_t committed, const std::vector<CameraRecords>& cams) {
  int64_t newest = -1;
  for (const auto& c : cams)
    if (!c.records.empty()) newest = std::max<int64_t>(newest, c.records.rbegin()->first);
  if (newest < static_cast<int64_t>(committed)) return committed;
  bool all = true;
  for (const auto& c : cams) all = all && c.records.count(static_cast<uint32_t>(newest));
  return static_cast<uint32_t>(all ? newest + 1 : newest);
}

// The index for sets [0, frame_count), with the per-camera and per-set counts recounted in info.
std::string rebuildIndex(uint32_t frame_count, const std::vector<CameraRecords>& cams, TakeInfo* info) {
  const size_t n = cams.size();
  std::string wal(kWalHeaderSize, '\0');
  encodeWalHeader(static_cast<uint32_t>(n), reinterpret_cast<uint8_t*>(wal.data()));
  std::vector<uint8_t> buf;
  info->incomplete_sets.clear();
  info->dropped_sets = 0;
  for (auto& c : info->cameras) c.frames_recorded = c.incomplete = c.raw_fallback = 0;
  for (uint32_t s = 0; s < frame_count; ++s) {
    WalEntry e{s, 0.0, std::vector<uint64_t>(n, kMissing)};
    bool complete = true, any = false;
    for (size_t i = 0; i < n; ++i) {
      auto it = cams[i].records.find(s);
      if (it != cams[i].records.end()) {
        e.offsets[i] = it->second.first;
        e.timestamp = it->second.second;
        ++info->cameras[i].frames_recorded;
        if (cams[i].fallbacks.count(s)) ++info->cameras[i].raw_fallback;
        any = true;
      } else {
        ++info->cameras[i].incomplete;
        complete = false;
      }
    }
    if (!complete) info->incomplete_sets.push_back(s);
    if (!any) ++info->dropped_sets;
    encodeWalEntry(e, &buf);
  }
  wal.append(buf.begin(), buf.end());
  info->frame_count = frame_count;
  return wal;
}

}  // namespace

RecoverResult recoverTake(const std::string& dir) {
  RecoverResult result;
  const std::string tj = takeJsonPath(dir);
  const std::string wp = walPath(dir);
  MUGEN_CHECK(fs::is_directory(fs::path(dir) / "frames"), dir, "not a take (no frames/ folder)");
  TakeInfo info;
  bool have_info = false;
  try {
    info = infoFromJson(readJsonFile(tj), tj);
    have_info = true;
  } catch (const Error&) {
    info = camerasFromFrameFiles(dir);
  }
  std::vector<CameraRecords> cams;
  std::string seen_codec;
  for (const auto& c : info.cameras) cams.push_back(scanFrameFile(dir, c, &seen_codec, &result));

  const uint32_t frame_count = recoveredFrameCount(committedSets(wp, cams), cams);
  std::error_code reserve_ec;  // the recorder's reserve for take.json: its space is for what follows
  fs::remove(takeJsonReservePath(dir), reserve_ec);
  if (!have_info && !seen_codec.empty()) info.codec = seen_codec;
  // Rewrite the index atomically and take.json with the recounted numbers.
  writeFileAtomic(wp, rebuildIndex(frame_count, cams, &info));
  result.frame_sets = frame_count;
  if (info.status == "recording" || !have_info) {
    info.status = "recovered";
    if (info.error.empty()) info.error = "the recorder stopped without finishing the take";
  }
  writeJsonAtomic(tj, infoToJson(info));
  // Count only frames that ended up referenced.
  result.frames = 0;
  for (const auto& c : info.cameras) result.frames += c.frames_recorded;
  return result;
}

}  // namespace mugen
