#include "core/take.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/uio.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <limits>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <thread>
#include <tbb/parallel_for.h>

#include "core/error.h"
#include "core/fileio.h"
#include "core/take_codec.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace mugen {

// ---- byte layouts (docs/formats.md, "Take") -------------------------------------------------
namespace {

constexpr char kFileMagic[8] = {'M', 'U', 'G', 'F', 'R', 'M', 'S', '1'};
constexpr char kWalMagic[8] = {'M', 'U', 'G', 'W', 'A', 'L', '0', '1'};
constexpr uint32_t kRecordMagic = 0x314D5246;  // "FRM1" little-endian
constexpr uint32_t kEntryMagic = 0x31544553;   // "SET1" little-endian
constexpr uint32_t kFormatVersion = 1;      // take.json
constexpr uint32_t kFrameFileVersion = 2;  // frame files: 2 adds the codec bytes to records
constexpr size_t kFileHeaderSize = 96;
constexpr size_t kRecordHeaderSize = 48;
constexpr size_t kWalHeaderSize = 16;
constexpr size_t kNameBytes = 64;
constexpr uint64_t kMissing = std::numeric_limits<uint64_t>::max();
// A record larger than this is corruption, not a camera: 16k x 16k x 3 bytes.
constexpr uint64_t kMaxPayload = 16384ull * 16384ull * 3ull;

void put32(uint8_t* p, uint32_t v) { std::memcpy(p, &v, 4); }
void put64(uint8_t* p, uint64_t v) { std::memcpy(p, &v, 8); }
uint32_t get32(const uint8_t* p) { uint32_t v; std::memcpy(&v, p, 4); return v; }
uint64_t get64(const uint8_t* p) { uint64_t v; std::memcpy(&v, p, 8); return v; }
double getF64(const uint8_t* p) { double v; std::memcpy(&v, p, 8); return v; }
void putF64(uint8_t* p, double v) { std::memcpy(p, &v, 8); }

size_t walEntrySize(size_t cameras) { return 20 + 8 * cameras; }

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
constexpr uint8_t kFlagRawFallback = 1;  // stored raw because the compressor could not keep up

void encodeRecordHeader(const RecordHeader& h, uint8_t* b) {
  std::memset(b, 0, kRecordHeaderSize);
  put32(b + 0, kRecordMagic);
  put32(b + 4, h.set_index);
  putF64(b + 8, h.timestamp);
  put32(b + 16, h.width);
  put32(b + 20, h.height);
  put32(b + 24, h.format);
  b[28] = static_cast<uint8_t>(h.codec);
  b[29] = static_cast<uint8_t>(h.filter);
  b[30] = h.flags;
  b[31] = 0;
  put64(b + 32, h.payload_size);
  put32(b + 40, h.payload_crc);
  put32(b + 44, crc32(b, 44));
}

// Returns the reason the header is invalid, or "" when it decodes.
std::string decodeRecordHeader(const uint8_t* b, RecordHeader* h) {
  if (get32(b) != kRecordMagic) return "bad record magic";
  if (get32(b + 44) != crc32(b, 44)) return "record header checksum mismatch";
  h->set_index = get32(b + 4);
  h->timestamp = getF64(b + 8);
  h->width = get32(b + 16);
  h->height = get32(b + 20);
  h->format = get32(b + 24);
  h->payload_size = get64(b + 32);
  h->payload_crc = get32(b + 40);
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

struct FileHeader {
  uint32_t camera_index = 0, camera_count = 0;
  std::string name;
};

void encodeFileHeader(const FileHeader& h, uint8_t* b) {
  std::memset(b, 0, kFileHeaderSize);
  std::memcpy(b, kFileMagic, 8);
  put32(b + 8, kFrameFileVersion);
  put32(b + 12, h.camera_index);
  put32(b + 16, h.camera_count);
  std::memcpy(b + 24, h.name.data(), std::min(h.name.size(), kNameBytes - 1));
  put32(b + 92, crc32(b, 92));
}

std::string decodeFileHeader(const uint8_t* b, FileHeader* h) {
  if (std::memcmp(b, kFileMagic, 8) != 0) return "not a mugen frame file (bad magic)";
  const uint32_t version = get32(b + 8);
  if (version > kFrameFileVersion)
    return "format version " + std::to_string(version) + " is newer than this reader (" +
           std::to_string(kFrameFileVersion) + ")";
  if (version == 0) return "format version 0 is invalid";
  if (get32(b + 92) != crc32(b, 92)) return "file header checksum mismatch";
  h->camera_index = get32(b + 12);
  h->camera_count = get32(b + 16);
  const char* name = reinterpret_cast<const char*>(b + 24);
  h->name.assign(name, strnlen(name, kNameBytes));
  return "";
}

std::string errnoText() { return std::strerror(errno); }

// Full write at the current position; returns false with errno set on failure.
bool writeAll(int fd, const void* data, size_t n) {
  const auto* p = static_cast<const uint8_t*>(data);
  while (n > 0) {
    const ssize_t w = ::write(fd, p, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    if (w == 0) {
      errno = ENOSPC;
      return false;
    }
    p += w;
    n -= static_cast<size_t>(w);
  }
  return true;
}

bool writevAll(int fd, iovec* iov, int cnt) {
  while (cnt > 0) {
    const ssize_t w = ::writev(fd, iov, cnt);
    if (w < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    if (w == 0) {
      errno = ENOSPC;
      return false;
    }
    size_t left = static_cast<size_t>(w);
    while (cnt > 0 && left >= iov->iov_len) {
      left -= iov->iov_len;
      ++iov;
      --cnt;
    }
    if (cnt > 0) {
      iov->iov_base = static_cast<uint8_t*>(iov->iov_base) + left;
      iov->iov_len -= left;
    }
  }
  return true;
}

bool readAt(int fd, void* data, size_t n, uint64_t offset) {
  auto* p = static_cast<uint8_t*>(data);
  while (n > 0) {
    const ssize_t r = ::pread(fd, p, n, static_cast<off_t>(offset));
    if (r < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    if (r == 0) return false;
    p += r;
    n -= static_cast<size_t>(r);
    offset += static_cast<uint64_t>(r);
  }
  return true;
}

std::string nowIso8601() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

std::string framesPath(const std::string& dir, const std::string& cam) {
  return (fs::path(dir) / "frames" / (cam + ".frames")).string();
}
std::string walPath(const std::string& dir) { return (fs::path(dir) / "frames" / "index.wal").string(); }
std::string takeJsonPath(const std::string& dir) { return (fs::path(dir) / "take.json").string(); }
std::string backgroundPath(const std::string& dir, const std::string& cam) {
  return (fs::path(dir) / "background" / (cam + ".png")).string();
}

bool validCameraName(const std::string& n) {
  if (n.empty() || n.size() >= kNameBytes || n == "." || n == "..") return false;
  return std::all_of(n.begin(), n.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.';
  });
}

// ---- take.json ---------------------------------------------------------------------------------

json infoToJson(const TakeInfo& info) {
  json j;
  j["version"] = info.version;
  j["source"] = info.source;
  j["fps"] = info.fps;
  j["frame_count"] = info.frame_count;
  j["created"] = info.created;
  j["status"] = info.status;
  j["error"] = info.error;
  j["has_ground_truth"] = info.has_ground_truth;
  j["dropped_sets"] = info.dropped_sets;
  j["incomplete_sets"] = info.incomplete_sets;
  j["codec"] = info.codec;
  j["raw_fallback_frames"] = info.rawFallbackFrames();
  json cams = json::array();
  for (const auto& c : info.cameras) {
    cams.push_back({{"name", c.name},
                    {"serial", c.serial},
                    {"width", c.width},
                    {"height", c.height},
                    {"pixel_format", pixelFormatName(c.format)},
                    {"frames_recorded", c.frames_recorded},
                    {"dropped", c.dropped},
                    {"incomplete", c.incomplete},
                    {"raw_fallback", c.raw_fallback}});
    if (c.masks) cams.back()["masks"] = true;
  }
  j["cameras"] = cams;
  return j;
}

template <typename T>
T field(const json& j, const char* key, const std::string& where) {
  if (!j.contains(key)) throw Error(where, std::string("missing field \"") + key + "\"");
  try {
    return j.at(key).get<T>();
  } catch (const json::exception& e) {
    throw Error(where, std::string("field \"") + key + "\" has the wrong type: " + e.what());
  }
}

TakeInfo infoFromJson(const json& j, const std::string& path) {
  MUGEN_CHECK(j.is_object(), path, "take.json is not a JSON object");
  TakeInfo info;
  info.version = field<uint32_t>(j, "version", path);
  MUGEN_CHECK(info.version >= 1 && info.version <= kFormatVersion, path + ": field \"version\"",
              "take version " << info.version << " is not supported (this reader knows 1.."
                              << kFormatVersion << ")");
  info.source = field<std::string>(j, "source", path);
  info.fps = field<double>(j, "fps", path);
  MUGEN_CHECK(std::isfinite(info.fps) && info.fps > 0, path + ": field \"fps\"",
              "frame rate must be positive and finite, got " << info.fps);
  info.frame_count = field<uint32_t>(j, "frame_count", path);
  info.created = j.value("created", std::string());
  info.status = field<std::string>(j, "status", path);
  info.error = j.value("error", std::string());
  info.has_ground_truth = j.value("has_ground_truth", false);
  info.dropped_sets = j.value("dropped_sets", uint64_t{0});
  info.incomplete_sets = field<std::vector<uint32_t>>(j, "incomplete_sets", path);
  // Takes from before frame compression have no codec: raw.
  info.codec = j.contains("codec") ? field<std::string>(j, "codec", path) : std::string("raw");
  FrameEncoding enc;
  MUGEN_CHECK(parseFrameEncoding(info.codec, &enc), path + ": field \"codec\"",
              "unknown frame codec \"" << info.codec << "\"");
  MUGEN_CHECK(j.contains("cameras") && j["cameras"].is_array(), path,
              "missing array field \"cameras\"");
  std::set<std::string> names;
  for (size_t i = 0; i < j["cameras"].size(); ++i) {
    const json& c = j["cameras"][i];
    const std::string where = path + ": cameras[" + std::to_string(i) + "]";
    MUGEN_CHECK(c.is_object(), where, "not an object");
    TakeCamera cam;
    cam.name = field<std::string>(c, "name", where);
    MUGEN_CHECK(validCameraName(cam.name), where + ".name",
                "camera name \"" << cam.name << "\" is not a valid file name");
    MUGEN_CHECK(names.insert(cam.name).second, where + ".name",
                "camera name \"" << cam.name << "\" appears twice");
    cam.serial = c.value("serial", std::string());
    cam.width = field<int>(c, "width", where);
    cam.height = field<int>(c, "height", where);
    MUGEN_CHECK(cam.width > 0 && cam.height > 0 && cam.width <= 16384 && cam.height <= 16384,
                where, "image size " << cam.width << "x" << cam.height << " is invalid");
    const auto pf = field<std::string>(c, "pixel_format", where);
    MUGEN_CHECK(parsePixelFormat(pf, &cam.format), where + ".pixel_format",
                "unknown pixel format \"" << pf << "\"");
    cam.frames_recorded = c.value("frames_recorded", uint64_t{0});
    cam.dropped = c.value("dropped", uint64_t{0});
    cam.incomplete = c.value("incomplete", uint64_t{0});
    cam.raw_fallback = c.value("raw_fallback", uint64_t{0});
    cam.masks = c.value("masks", false);
    info.cameras.push_back(cam);
  }
  MUGEN_CHECK(!info.cameras.empty(), path, "take lists no cameras");
  for (uint32_t s : info.incomplete_sets)
    MUGEN_CHECK(s < info.frame_count, path + ": field \"incomplete_sets\"",
                "frame set " << s << " is past the frame count " << info.frame_count);
  return info;
}

// ---- the write-ahead index -----------------------------------------------------------------------

struct WalEntry {
  uint32_t set_index = 0;
  double timestamp = 0;
  std::vector<uint64_t> offsets;  // kMissing where the camera has no image
};

void encodeWalEntry(const WalEntry& e, std::vector<uint8_t>* out) {
  const size_t base = out->size();
  out->resize(base + walEntrySize(e.offsets.size()));
  uint8_t* b = out->data() + base;
  put32(b, kEntryMagic);
  put32(b + 4, e.set_index);
  putF64(b + 8, e.timestamp);
  for (size_t i = 0; i < e.offsets.size(); ++i) put64(b + 16 + 8 * i, e.offsets[i]);
  const size_t body = 16 + 8 * e.offsets.size();
  put32(b + body, crc32(b, body));
}

void encodeWalHeader(uint32_t cameras, uint8_t* b) {
  std::memcpy(b, kWalMagic, 8);
  put32(b + 8, kFormatVersion);
  put32(b + 12, cameras);
}

// Reads the WAL. strict: any defect is an Error; otherwise stops at the first bad entry and
// returns what came before it (recovery).
std::vector<WalEntry> readWal(const std::string& path, size_t cameras, bool strict,
                              uint64_t* valid_bytes = nullptr) {
  std::vector<uint8_t> bytes = readFileBytes(path);
  MUGEN_CHECK(bytes.size() >= kWalHeaderSize, atOffset(path, 0),
              "index is truncated: " << bytes.size() << " bytes, the header alone is "
                                     << kWalHeaderSize);
  MUGEN_CHECK(std::memcmp(bytes.data(), kWalMagic, 8) == 0, atOffset(path, 0),
              "not a mugen frame index (bad magic)");
  const uint32_t version = get32(bytes.data() + 8);
  MUGEN_CHECK(version >= 1 && version <= kFormatVersion, atOffset(path, 8),
              "index version " << version << " is not supported");
  const uint32_t n_cams = get32(bytes.data() + 12);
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
    else if (get32(b) != kEntryMagic)
      why = "bad index entry magic";
    else if (get32(b + esize - 4) != crc32(b, esize - 4))
      why = "index entry checksum mismatch";
    if (!why.empty()) {
      if (strict) throw Error(atOffset(path, off), why + " (entry " + std::to_string(entries.size()) + ")");
      break;
    }
    WalEntry e;
    e.set_index = get32(b + 4);
    e.timestamp = getF64(b + 8);
    e.offsets.resize(cameras);
    for (size_t i = 0; i < cameras; ++i) e.offsets[i] = get64(b + 16 + 8 * i);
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

class Fd {
 public:
  Fd() = default;
  explicit Fd(int fd) : fd_(fd) {}
  ~Fd() { reset(); }
  Fd(Fd&& o) noexcept : fd_(o.fd_) { o.fd_ = -1; }
  Fd& operator=(Fd&& o) noexcept {
    if (this != &o) {
      reset();
      fd_ = o.fd_;
      o.fd_ = -1;
    }
    return *this;
  }
  int get() const { return fd_; }
  void reset() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }

 private:
  int fd_ = -1;
};

uint64_t fileSize(int fd) {
  struct stat st {};
  if (::fstat(fd, &st) != 0) return 0;
  return static_cast<uint64_t>(st.st_size);
}

// Background plates as PNG: 1-byte formats (mono, raw Bayer) as 8-bit grey, Mono16 as 16-bit
// grey, RGB8 as colour. The plate keeps the camera's own pixel format.
std::string encodePng(const Image& img, const std::string& where) {
  MUGEN_CHECK(img.data.size() == img.expectedSize() && img.width > 0, where,
              "plate has " << img.data.size() << " bytes for " << img.width << "x" << img.height);
  cv::Mat m;
  std::vector<uint8_t> copy = img.data;
  if (img.format == PixelFormat::kRgb8) {
    cv::Mat rgb(img.height, img.width, CV_8UC3, copy.data());
    cv::cvtColor(rgb, m, cv::COLOR_RGB2BGR);
  } else if (img.format == PixelFormat::kMono16) {
    m = cv::Mat(img.height, img.width, CV_16UC1, copy.data()).clone();
  } else {
    m = cv::Mat(img.height, img.width, CV_8UC1, copy.data()).clone();
  }
  std::vector<uint8_t> buf;
  MUGEN_CHECK(cv::imencode(".png", m, buf), where, "PNG encoding failed");
  return std::string(buf.begin(), buf.end());
}

}  // namespace

// ---- TakeWriter ---------------------------------------------------------------------------------

struct TakeWriter::Impl {
  std::string dir;
  TakeInfo info;
  TakeWriterOptions options;
  std::vector<Fd> frame_fds;
  std::vector<uint64_t> frame_offsets;  // end of the last complete record per camera
  Fd wal_fd;
  uint64_t wal_offset = 0;
  bool have_set = false;
  uint32_t last_set = 0;
  bool failed = false;
  std::string failure;
  bool finished = false;
  std::chrono::steady_clock::time_point last_sync;
  std::vector<uint8_t> wal_buf;
  // options.background_sync: the sync thread and what it found.
  std::thread sync_thread;
  std::mutex sync_mutex;
  std::condition_variable sync_cv;
  bool sync_stop = false;
  std::string sync_error;

  void syncLoop() {
    std::unique_lock<std::mutex> lock(sync_mutex);
    while (!sync_stop) {
      sync_cv.wait_for(lock, std::chrono::duration<double>(options.fsync_interval_s));
      if (sync_stop) break;
      lock.unlock();
      std::string err;
      for (auto& fd : frame_fds)
        if (err.empty() && ::fdatasync(fd.get()) != 0) err = dir + ": fdatasync of a frame file failed: " + errnoText();
      if (err.empty() && ::fdatasync(wal_fd.get()) != 0) err = walPath(dir) + ": fdatasync failed: " + errnoText();
      lock.lock();
      if (!err.empty()) {
        sync_error = err;
        break;
      }
    }
  }
  void stopSyncThread() {
    if (!sync_thread.joinable()) return;
    {
      std::lock_guard<std::mutex> lock(sync_mutex);
      sync_stop = true;
    }
    sync_cv.notify_all();
    sync_thread.join();
  }

  void fail(const std::string& where, const std::string& why) {
    failed = true;
    failure = where + ": " + why;
    throw Error(where, why);
  }

  void syncAll() {
    for (auto& fd : frame_fds)
      if (::fdatasync(fd.get()) != 0) fail(dir, "fdatasync of a frame file failed: " + errnoText());
    if (::fdatasync(wal_fd.get()) != 0) fail(walPath(dir), "fdatasync failed: " + errnoText());
    last_sync = std::chrono::steady_clock::now();
  }

  void writeInfo() { writeJsonAtomic(takeJsonPath(dir), infoToJson(info)); }
};

TakeWriter::TakeWriter(const std::string& dir, const Rig& rig, const TakeInfo& info,
                       TakeWriterOptions options)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.dir = dir;
  m.info = info;
  m.options = options;
  MUGEN_CHECK(!info.cameras.empty(), dir, "a take needs at least one camera");
  std::set<std::string> names;
  for (size_t i = 0; i < info.cameras.size(); ++i) {
    const auto& c = info.cameras[i];
    MUGEN_CHECK(validCameraName(c.name), dir,
                "camera " << i << " name \"" << c.name << "\" is not a valid file name");
    MUGEN_CHECK(names.insert(c.name).second, dir, "camera name \"" << c.name << "\" appears twice");
    MUGEN_CHECK(c.width > 0 && c.height > 0 && bytesPerPixel(c.format) > 0, "camera " + c.name,
                "invalid image size or pixel format " << c.width << "x" << c.height);
  }
  std::error_code ec;
  fs::create_directories(fs::path(dir) / "frames", ec);
  if (ec) throw Error(dir, "cannot create take directory: " + ec.message());
  MUGEN_CHECK(!fs::exists(takeJsonPath(dir)) && !fs::exists(walPath(dir)), dir,
              "already contains a take");
  m.info.frame_count = 0;
  m.info.incomplete_sets.clear();
  m.info.dropped_sets = 0;
  m.info.status = "recording";
  m.info.error.clear();
  if (m.info.created.empty()) m.info.created = nowIso8601();
  for (auto& c : m.info.cameras) c.frames_recorded = c.dropped = c.incomplete = c.raw_fallback = 0;
  m.info.codec = frameEncodingName(options.encoding);
  // A studio that is not calibrated yet records without rig.json; calibration adds it later.
  if (!rig.cameras.empty()) rig.save((fs::path(dir) / "rig.json").string());

  for (size_t i = 0; i < info.cameras.size(); ++i) {
    const std::string path = framesPath(dir, info.cameras[i].name);
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
    if (fd < 0) throw Error(path, "cannot create frame file: " + errnoText());
    m.frame_fds.emplace_back(fd);
    uint8_t hdr[kFileHeaderSize];
    encodeFileHeader({static_cast<uint32_t>(i), static_cast<uint32_t>(info.cameras.size()),
                      info.cameras[i].name},
                     hdr);
    if (!writeAll(fd, hdr, sizeof hdr)) throw Error(path, "cannot write header: " + errnoText());
    m.frame_offsets.push_back(kFileHeaderSize);
  }
  const std::string wp = walPath(dir);
  const int wfd = ::open(wp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (wfd < 0) throw Error(wp, "cannot create index: " + errnoText());
  m.wal_fd = Fd(wfd);
  uint8_t wh[kWalHeaderSize];
  encodeWalHeader(static_cast<uint32_t>(info.cameras.size()), wh);
  if (!writeAll(wfd, wh, sizeof wh)) throw Error(wp, "cannot write header: " + errnoText());
  m.wal_offset = kWalHeaderSize;
  // take.json with status "recording" names the cameras for recoverTake() after a crash; the
  // reader refuses it until finish() or recovery replaces it.
  m.writeInfo();
  m.syncAll();
  if (m.options.background_sync) m.sync_thread = std::thread([&m] { m.syncLoop(); });
}

TakeWriter::~TakeWriter() {
  if (!impl_) return;
  impl_->stopSyncThread();
  if (impl_->finished) return;
  for (auto& fd : impl_->frame_fds) ::fdatasync(fd.get());
  ::fdatasync(impl_->wal_fd.get());
}

void TakeWriter::writeSet(uint32_t set_index, double timestamp,
                          const std::vector<std::optional<Image>>& images) {
  std::vector<EncodedFrame> encoded(images.size());
  const FrameEncoding enc = impl_->options.encoding;
  if (enc.codec != FrameCodec::kRaw) {
    const auto& cams = impl_->info.cameras;
    tbb::parallel_for(size_t{0}, images.size(), [&](size_t i) {
      // A mismatched image is left for the checks below to name.
      if (images[i] && i < cams.size() && images[i]->data.size() == images[i]->expectedSize() &&
          images[i]->width == cams[i].width && images[i]->height == cams[i].height &&
          images[i]->format == cams[i].format)
        encoded[i] = encodeFrame(*images[i], enc);
    });
  }
  writeSet(set_index, timestamp, images, encoded);
}

void TakeWriter::writeSet(uint32_t set_index, double timestamp, const std::vector<std::optional<Image>>& images,
                          const std::vector<EncodedFrame>& encoded) {
  Impl& m = *impl_;
  MUGEN_CHECK(!m.finished, m.dir, "writeSet after finish()");
  MUGEN_CHECK(!m.failed, m.dir, "take already ended by an earlier error: " << m.failure);
  if (m.options.background_sync) {
    std::string err;
    {
      std::lock_guard<std::mutex> lock(m.sync_mutex);
      err = m.sync_error;
    }
    if (!err.empty()) m.fail("frame set " + std::to_string(set_index), err);
  }
  const size_t n = m.info.cameras.size();
  MUGEN_CHECK(images.size() == n && encoded.size() == n, m.dir + ": frame set " + std::to_string(set_index),
              images.size() << " images and " << encoded.size() << " encoded frames for " << n << " cameras");
  MUGEN_CHECK(!m.have_set || set_index > m.last_set, m.dir + ": frame set " + std::to_string(set_index),
              "frame sets must be written in increasing order (last was " << m.last_set << ")");
  MUGEN_CHECK(set_index < std::numeric_limits<uint32_t>::max(), m.dir, "frame set index overflow");
  for (size_t i = 0; i < n; ++i) {
    if (!images[i]) continue;
    const auto& c = m.info.cameras[i];
    const Image& img = *images[i];
    MUGEN_CHECK(img.width == c.width && img.height == c.height && img.format == c.format &&
                    img.data.size() == img.expectedSize(),
                "camera " + c.name + ", frame set " + std::to_string(set_index),
                "image " << img.width << "x" << img.height << " " << pixelFormatName(img.format)
                         << " (" << img.data.size() << " bytes) does not match the camera's "
                         << c.width << "x" << c.height << " " << pixelFormatName(c.format));
  }
  // Sets skipped entirely (no camera delivered) are indexed as empty so indices stay dense.
  const uint32_t first = m.have_set ? m.last_set + 1 : 0;
  m.wal_buf.clear();
  for (uint32_t s = first; s < set_index; ++s) {
    encodeWalEntry({s, 0.0, std::vector<uint64_t>(n, kMissing)}, &m.wal_buf);
  }
  WalEntry entry{set_index, timestamp, std::vector<uint64_t>(n, kMissing)};
  for (size_t i = 0; i < n; ++i) {
    if (!images[i]) continue;
    const Image& img = *images[i];
    RecordHeader h;
    h.set_index = set_index;
    h.timestamp = timestamp;
    h.width = static_cast<uint32_t>(img.width);
    h.height = static_cast<uint32_t>(img.height);
    h.format = static_cast<uint32_t>(img.format);
    const EncodedFrame& e = encoded[i];
    const bool packed = e.encoding.codec != FrameCodec::kRaw;
    const std::vector<uint8_t>& stored = packed ? e.bytes : img.data;
    h.codec = e.encoding.codec;
    h.filter = packed ? e.encoding.filter : FrameFilter::kNone;
    h.flags = !packed && e.raw_fallback ? kFlagRawFallback : 0;
    h.payload_size = stored.size();
    h.payload_crc = crc32(stored.data(), stored.size());
    uint8_t hb[kRecordHeaderSize];
    encodeRecordHeader(h, hb);
    iovec iov[2] = {{hb, kRecordHeaderSize}, {const_cast<uint8_t*>(stored.data()), stored.size()}};
    const int fd = m.frame_fds[i].get();
    if (!writevAll(fd, iov, 2)) {
      const std::string why = errnoText();
      // Cut the torn record off so the file ends on a record boundary.
      if (::ftruncate(fd, static_cast<off_t>(m.frame_offsets[i])) == 0)
        ::lseek(fd, static_cast<off_t>(m.frame_offsets[i]), SEEK_SET);
      m.fail("camera " + m.info.cameras[i].name + ", frame set " + std::to_string(set_index) + ", " +
                 atOffset(framesPath(m.dir, m.info.cameras[i].name), m.frame_offsets[i]),
             "write failed: " + why);
    }
    entry.offsets[i] = m.frame_offsets[i];
    m.frame_offsets[i] += kRecordHeaderSize + stored.size();
  }
  encodeWalEntry(entry, &m.wal_buf);
  if (!writeAll(m.wal_fd.get(), m.wal_buf.data(), m.wal_buf.size())) {
    const std::string why = errnoText();
    if (::ftruncate(m.wal_fd.get(), static_cast<off_t>(m.wal_offset)) == 0)
      ::lseek(m.wal_fd.get(), static_cast<off_t>(m.wal_offset), SEEK_SET);
    m.fail("frame set " + std::to_string(set_index) + ", " + atOffset(walPath(m.dir), m.wal_offset),
           "index write failed: " + why);
  }
  m.wal_offset += m.wal_buf.size();
  // Commit the set to the in-memory counts only once it is fully on disk.
  for (uint32_t s = first; s < set_index; ++s) {
    m.info.incomplete_sets.push_back(s);
    ++m.info.dropped_sets;
    for (auto& c : m.info.cameras) ++c.incomplete;
  }
  bool complete = true;
  bool any = false;
  for (size_t i = 0; i < n; ++i) {
    if (images[i]) {
      ++m.info.cameras[i].frames_recorded;
      if (encoded[i].raw_fallback && encoded[i].encoding.codec == FrameCodec::kRaw) ++m.info.cameras[i].raw_fallback;
      any = true;
    } else {
      ++m.info.cameras[i].incomplete;
      complete = false;
    }
  }
  if (!complete) m.info.incomplete_sets.push_back(set_index);
  if (!any) ++m.info.dropped_sets;
  m.have_set = true;
  m.last_set = set_index;
  m.info.frame_count = set_index + 1;
  if (m.options.background_sync) return;
  const auto now = std::chrono::steady_clock::now();
  if (std::chrono::duration<double>(now - m.last_sync).count() >= m.options.fsync_interval_s)
    m.syncAll();
}

void TakeWriter::countDropped(size_t camera, uint64_t n) {
  MUGEN_CHECK(camera < impl_->info.cameras.size(), impl_->dir, "camera index " << camera << " out of range");
  impl_->info.cameras[camera].dropped += n;
}

void TakeWriter::writeBackground(size_t camera, const Image& plate) {
  Impl& m = *impl_;
  MUGEN_CHECK(camera < m.info.cameras.size(), m.dir, "camera index " << camera << " out of range");
  const auto& c = m.info.cameras[camera];
  MUGEN_CHECK(plate.width == c.width && plate.height == c.height && plate.format == c.format,
              "camera " + c.name + ": background plate",
              "plate " << plate.width << "x" << plate.height << " " << pixelFormatName(plate.format)
                       << " does not match the camera");
  std::error_code ec;
  fs::create_directories(fs::path(m.dir) / "background", ec);
  if (ec) throw Error(m.dir + "/background", "cannot create: " + ec.message());
  const std::string path = backgroundPath(m.dir, c.name);
  writeFileAtomic(path, encodePng(plate, path));
}

void TakeWriter::finish(const std::string& status, const std::string& error) {
  Impl& m = *impl_;
  MUGEN_CHECK(!m.finished, m.dir, "finish() called twice");
  MUGEN_CHECK(status == "complete" || status == "aborted", m.dir,
              "finish status must be \"complete\" or \"aborted\", got \"" << status << "\"");
  m.stopSyncThread();
  std::string err = error;
  std::string st = status;
  {
    std::lock_guard<std::mutex> lock(m.sync_mutex);
    if (!m.sync_error.empty() && !m.failed) {
      m.failed = true;
      m.failure = m.sync_error;
    }
  }
  if (m.failed) {
    st = "aborted";
    if (err.empty()) err = m.failure;
  }
  try {
    if (!m.failed) m.syncAll();
  } catch (const Error& e) {
    st = "aborted";
    if (err.empty()) err = e.what();
  }
  m.info.status = st;
  m.info.error = err;
  m.writeInfo();
  m.finished = true;
  m.frame_fds.clear();
  m.wal_fd.reset();
}

const TakeInfo& TakeWriter::info() const { return impl_->info; }
const std::string& TakeWriter::dir() const { return impl_->dir; }

// ---- TakeReader ---------------------------------------------------------------------------------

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
  const std::vector<uint8_t> bytes = readFileBytes(path);
  cv::Mat m8 = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
  MUGEN_CHECK(!m8.empty(), path + ", camera " + c.name, "not a readable PNG");
  MUGEN_CHECK(m8.cols == c.width && m8.rows == c.height, path + ", camera " + c.name,
              "plate is " << m8.cols << "x" << m8.rows << ", the camera " << c.width << "x" << c.height);
  Image img;
  img.width = c.width;
  img.height = c.height;
  img.format = c.format;
  cv::Mat conv;
  if (c.format == PixelFormat::kRgb8) {
    MUGEN_CHECK(m8.type() == CV_8UC3, path + ", camera " + c.name, "plate is not 8-bit colour");
    cv::cvtColor(m8, conv, cv::COLOR_BGR2RGB);
  } else if (c.format == PixelFormat::kMono16) {
    MUGEN_CHECK(m8.type() == CV_16UC1, path + ", camera " + c.name, "plate is not 16-bit grey");
    conv = m8;
  } else {
    MUGEN_CHECK(m8.type() == CV_8UC1, path + ", camera " + c.name, "plate is not 8-bit grey");
    conv = m8;
  }
  if (!conv.isContinuous()) conv = conv.clone();
  img.data.assign(conv.data, conv.data + img.expectedSize());
  return img;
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

// ---- recovery -------------------------------------------------------------------------------------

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
    // take.json is missing or damaged: the frame files name their cameras.
  }
  if (!have_info) {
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
      // The first record gives the image size and format.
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
    for (auto& [i, c] : by_index) {
      MUGEN_CHECK(c.width > 0, framesPath(dir, c.name),
                  "camera " << c.name << " has no readable record to tell its image size");
      info.cameras.push_back(c);
    }
    info.source = "unknown";
    info.created = nowIso8601();
  }
  const size_t n = info.cameras.size();

  // Scan every frame file, keeping the valid prefix of records and cutting the torn tail.
  std::vector<std::map<uint32_t, std::pair<uint64_t, double>>> records(n);
  std::vector<std::set<uint32_t>> fallbacks(n);  // records flagged as raw fallback
  std::string seen_codec;
  for (size_t i = 0; i < n; ++i) {
    const auto& c = info.cameras[i];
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
      records[i][h.set_index] = {off, h.timestamp};
      if (h.flags & kFlagRawFallback) fallbacks[i].insert(h.set_index);
      if (h.codec != FrameCodec::kRaw && seen_codec.empty()) seen_codec = frameEncodingName({h.codec, h.filter});
      last = h.set_index;
      off += kRecordHeaderSize + h.payload_size;
    }
    if (off < size) {
      result.discarded_bytes += size - off;
      if (::ftruncate(fd.get(), static_cast<off_t>(off)) != 0)
        throw Error(path, "cannot cut the torn tail: " + errnoText());
    }
    result.frames += records[i].size();
  }

  // The valid prefix of the old index tells which sets the recorder had committed, including
  // sets with no image at all.
  uint32_t committed = 0;  // sets [0, committed) were committed to the index
  if (fs::exists(wp)) {
    try {
      const auto old = readWal(wp, n, false);
      for (const auto& e : old) {
        bool ok = true;
        for (size_t i = 0; i < n && ok; ++i)
          if (e.offsets[i] != kMissing) {
            auto it = records[i].find(e.set_index);
            ok = it != records[i].end() && it->second.first == e.offsets[i];
          }
        if (!ok) break;
        committed = e.set_index + 1;
      }
    } catch (const Error&) {
      // An unreadable index is rebuilt from the frame files alone.
    }
  }
  // Sets past the committed index: the recorder writes one set at a time, so only the newest
  // set can have been cut mid-write. Earlier ones that lack a camera really lacked it; the
  // newest is kept only when every camera's record made it.
  uint32_t frame_count = committed;
  {
    int64_t newest = -1;
    for (size_t i = 0; i < n; ++i)
      if (!records[i].empty()) newest = std::max<int64_t>(newest, records[i].rbegin()->first);
    if (newest >= static_cast<int64_t>(committed)) {
      bool all = true;
      for (size_t i = 0; i < n; ++i) all = all && records[i].count(static_cast<uint32_t>(newest));
      frame_count = static_cast<uint32_t>(all ? newest + 1 : newest);
    }
  }

  // Rewrite the index atomically and take.json with the recounted numbers.
  std::string wal(kWalHeaderSize, '\0');
  encodeWalHeader(static_cast<uint32_t>(n), reinterpret_cast<uint8_t*>(wal.data()));
  std::vector<uint8_t> buf;
  info.incomplete_sets.clear();
  info.dropped_sets = 0;
  for (auto& c : info.cameras) c.frames_recorded = c.incomplete = c.raw_fallback = 0;
  if (!have_info && !seen_codec.empty()) info.codec = seen_codec;
  for (uint32_t s = 0; s < frame_count; ++s) {
    WalEntry e{s, 0.0, std::vector<uint64_t>(n, kMissing)};
    bool complete = true, any = false;
    for (size_t i = 0; i < n; ++i) {
      auto it = records[i].find(s);
      if (it != records[i].end()) {
        e.offsets[i] = it->second.first;
        e.timestamp = it->second.second;
        ++info.cameras[i].frames_recorded;
        if (fallbacks[i].count(s)) ++info.cameras[i].raw_fallback;
        any = true;
      } else {
        ++info.cameras[i].incomplete;
        complete = false;
      }
    }
    if (!complete) info.incomplete_sets.push_back(s);
    if (!any) ++info.dropped_sets;
    encodeWalEntry(e, &buf);
  }
  wal.append(buf.begin(), buf.end());
  writeFileAtomic(wp, wal);
  info.frame_count = frame_count;
  result.frame_sets = frame_count;
  const std::string prior = info.status;
  if (prior == "recording" || !have_info) {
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
