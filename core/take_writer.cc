// TakeWriter: frame files and the write-ahead index appended with write/writev, synced every
// fsync_interval_s (inline or on a thread of its own), take.json written atomically at the end.
#include "core/take.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <condition_variable>
#include <filesystem>
#include <limits>
#include <mutex>
#include <set>
#include <thread>
#include <tbb/parallel_for.h>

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

  // Holds kTakeJsonReserveBytes on the take's disk (allocated, not sparse) for the final take.json.
  void reserveTakeJsonSpace() {
    const std::string path = takeJsonReservePath(dir);
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) throw Error(path, "cannot create: " + errnoText());
    Fd f(fd);
    int rc = ::posix_fallocate(fd, 0, static_cast<off_t>(kTakeJsonReserveBytes));
    if (rc == EOPNOTSUPP || rc == EINVAL) {  // a file system without fallocate: write the bytes
      const std::vector<uint8_t> zeros(kTakeJsonReserveBytes, 0);
      rc = writeAll(fd, zeros.data(), zeros.size()) ? 0 : errno;
    }
    if (rc != 0) {
      std::error_code ec;
      fs::remove(path, ec);
      throw Error(path, "cannot reserve " + std::to_string(kTakeJsonReserveBytes) +
                            " bytes for take.json: " + std::strerror(rc));
    }
  }
  void releaseTakeJsonSpace() {
    std::error_code ec;
    fs::remove(takeJsonReservePath(dir), ec);
  }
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
  m.reserveTakeJsonSpace();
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
  writeFileAtomic(path, encodePlatePng(plate, path));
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
  m.releaseTakeJsonSpace();
  m.writeInfo();
  m.finished = true;
  m.frame_fds.clear();
  m.wal_fd.reset();
}

const TakeInfo& TakeWriter::info() const { return impl_->info; }

}  // namespace mugen
