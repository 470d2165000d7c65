#include "capture/monitor/feed.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>

#include "core/error.h"

namespace mugen::capture::monitor {

namespace {

constexpr uint32_t kMagic = 0x4d4f4e31;  // "MON1"
constexpr uint32_t kVersion = 1;
constexpr int64_t kHeartbeatNs = 2'000'000'000;  // a monitor silent this long is gone
constexpr size_t kSlots = 3;                      // two frame slots and the plate

struct Header {
  uint32_t magic, version, cameras, pad;
  std::atomic<int64_t> heartbeat_ns;  // steady clock; written by the monitor
  std::atomic<int64_t> period_ns;     // what the monitor asked for
  std::atomic<uint64_t> frames_fed;
  uint64_t total_bytes;
};

struct SlotMeta {
  std::atomic<uint64_t> seq;  // odd while being written
  int32_t width, height;
  uint32_t format, pad;
  uint64_t bytes, frame_count;
  double host_time_s;
};

struct CamHeader {
  char name[64];
  int32_t width, height;
  uint32_t format, pad;
  uint64_t slot_bytes, data_offset;
  std::atomic<int64_t> last_copy_ns;
  std::atomic<uint32_t> latest;  // frame slot 0 or 1 holding the newest frame
  uint32_t pad2;
  SlotMeta slots[kSlots];
};

static_assert(std::atomic<uint64_t>::is_always_lock_free && std::atomic<int64_t>::is_always_lock_free);

int64_t nowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

CamHeader* cams(void* base) {
  return reinterpret_cast<CamHeader*>(static_cast<uint8_t*>(base) + sizeof(Header));
}
uint8_t* slotData(void* base, const CamHeader& c, size_t slot) {
  return static_cast<uint8_t*>(base) + c.data_offset + slot * c.slot_bytes;
}

void writeSlot(void* base, CamHeader& c, size_t slot, const Image& img, uint64_t count, double t) {
  SlotMeta& m = c.slots[slot];
  const uint64_t s = m.seq.load(std::memory_order_relaxed);
  m.seq.store(s + 1, std::memory_order_relaxed);
  std::atomic_thread_fence(std::memory_order_release);
  m.width = img.width;
  m.height = img.height;
  m.format = static_cast<uint32_t>(img.format);
  m.bytes = img.data.size();
  m.frame_count = count;
  m.host_time_s = t;
  std::memcpy(slotData(base, c, slot), img.data.data(), img.data.size());
  m.seq.store(s + 2, std::memory_order_release);
}

// Copies a slot out; false when it is empty or was being written meanwhile.
bool readSlot(const void* base, const CamHeader& c, size_t slot, FeedFrame* out, uint64_t* seq_out) {
  const SlotMeta& m = c.slots[slot];
  const uint64_t s1 = m.seq.load(std::memory_order_acquire);
  if (s1 == 0 || (s1 & 1)) return false;
  const uint64_t bytes = m.bytes;
  if (bytes > c.slot_bytes) return false;
  out->image.width = m.width;
  out->image.height = m.height;
  out->image.format = static_cast<PixelFormat>(m.format);
  out->frame_count = m.frame_count;
  out->host_time_s = m.host_time_s;
  out->image.data.resize(bytes);
  std::memcpy(out->image.data.data(), slotData(const_cast<void*>(base), c, slot), bytes);
  std::atomic_thread_fence(std::memory_order_acquire);
  if (m.seq.load(std::memory_order_relaxed) != s1) return false;
  if (seq_out) *seq_out = s1;
  return out->image.expectedSize() == bytes;
}

}  // namespace

FeedWriter::FeedWriter(const std::string& name, const std::vector<FeedCamera>& cameras, gid_t group) : name_(name) {
  size_t offset = sizeof(Header) + cameras.size() * sizeof(CamHeader);
  offset = (offset + 4095) & ~size_t{4095};
  std::vector<uint64_t> slot_bytes;
  for (const auto& c : cameras) {
    const uint64_t b = (static_cast<uint64_t>(std::max(c.width, 0)) * std::max(c.height, 0) *
                            bytesPerPixel(c.format) + 63) & ~uint64_t{63};
    slot_bytes.push_back(b);
    offset += kSlots * b;
  }
  bytes_ = offset;
  ::shm_unlink(name_.c_str());  // a segment left by a killed daemon of the same pid
  const int fd = ::shm_open(name_.c_str(), O_CREAT | O_EXCL | O_RDWR, 0660);
  MUGEN_CHECK(fd >= 0, "monitor feed " + name_, "shm_open: " << std::strerror(errno));
  if (group != static_cast<gid_t>(-1) && ::fchown(fd, static_cast<uid_t>(-1), group) != 0) {
    // Not fatal: the owner can still attach.
  }
  if (::ftruncate(fd, static_cast<off_t>(bytes_)) != 0) {
    const int e = errno;
    ::close(fd);
    ::shm_unlink(name_.c_str());
    throw Error("monitor feed " + name_, std::string("ftruncate: ") + std::strerror(e));
  }
  base_ = ::mmap(nullptr, bytes_, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
  ::close(fd);
  if (base_ == MAP_FAILED) {
    base_ = nullptr;
    ::shm_unlink(name_.c_str());
    throw Error("monitor feed " + name_, std::string("mmap: ") + std::strerror(errno));
  }
  auto* h = new (base_) Header{};
  h->cameras = static_cast<uint32_t>(cameras.size());
  h->total_bytes = bytes_;
  h->heartbeat_ns.store(0);
  h->period_ns.store(0);
  h->frames_fed.store(0);
  size_t data = (sizeof(Header) + cameras.size() * sizeof(CamHeader) + 4095) & ~size_t{4095};
  for (size_t i = 0; i < cameras.size(); ++i) {
    auto* c = new (&cams(base_)[i]) CamHeader{};
    std::strncpy(c->name, cameras[i].name.c_str(), sizeof c->name - 1);
    c->width = cameras[i].width;
    c->height = cameras[i].height;
    c->format = static_cast<uint32_t>(cameras[i].format);
    c->slot_bytes = slot_bytes[i];
    c->data_offset = data;
    data += kSlots * slot_bytes[i];
  }
  h->version = kVersion;
  std::atomic_thread_fence(std::memory_order_release);
  h->magic = kMagic;  // last: a reader that sees it sees the layout
}

FeedWriter::~FeedWriter() {
  if (base_) ::munmap(base_, bytes_);
  ::shm_unlink(name_.c_str());
}

void FeedWriter::offer(size_t camera, const Image& img, uint64_t frame_count, double host_time_s) {
  auto* h = static_cast<Header*>(base_);
  if (camera >= h->cameras) return;
  const int64_t now = nowNs();
  if (now - h->heartbeat_ns.load(std::memory_order_relaxed) > kHeartbeatNs) return;
  CamHeader& c = cams(base_)[camera];
  if (now - c.last_copy_ns.load(std::memory_order_relaxed) < h->period_ns.load(std::memory_order_relaxed)) return;
  if (img.data.size() > c.slot_bytes) return;
  c.last_copy_ns.store(now, std::memory_order_relaxed);
  const uint32_t slot = 1 - c.latest.load(std::memory_order_relaxed);
  writeSlot(base_, c, slot, img, frame_count, host_time_s);
  c.latest.store(slot, std::memory_order_release);
  h->frames_fed.fetch_add(1, std::memory_order_relaxed);
}

void FeedWriter::setPlate(size_t camera, const Image& img) {
  auto* h = static_cast<Header*>(base_);
  if (camera >= h->cameras) return;
  CamHeader& c = cams(base_)[camera];
  if (img.data.size() > c.slot_bytes) return;
  writeSlot(base_, c, 2, img, 0, 0);
}

uint64_t FeedWriter::framesFed() const { return static_cast<Header*>(base_)->frames_fed.load(); }

FeedReader::FeedReader(const std::string& name) : name_(name) {
  const int fd = ::shm_open(name_.c_str(), O_RDWR, 0);
  MUGEN_CHECK(fd >= 0, "monitor feed " + name_, "shm_open: " << std::strerror(errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0 || st.st_size < static_cast<off_t>(sizeof(Header))) {
    ::close(fd);
    throw Error("monitor feed " + name_, "segment too small to be a monitor feed");
  }
  bytes_ = static_cast<size_t>(st.st_size);
  base_ = ::mmap(nullptr, bytes_, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
  ::close(fd);
  MUGEN_CHECK(base_ != MAP_FAILED, "monitor feed " + name_, "mmap: " << std::strerror(errno));
  const auto* h = static_cast<const Header*>(base_);
  std::atomic_thread_fence(std::memory_order_acquire);
  const bool ok = h->magic == kMagic && h->version == kVersion && h->total_bytes == bytes_ &&
                  sizeof(Header) + h->cameras * sizeof(CamHeader) <= bytes_;
  if (ok)
    for (size_t i = 0; i < h->cameras; ++i) {
      const CamHeader& c = cams(base_)[i];
      if (c.data_offset + kSlots * c.slot_bytes > bytes_) {
        ::munmap(base_, bytes_);
        base_ = nullptr;
        throw Error("monitor feed " + name_, "camera " + std::to_string(i) + "'s slots lie outside the segment");
      }
    }
  if (!ok) {
    ::munmap(base_, bytes_);
    base_ = nullptr;
    throw Error("monitor feed " + name_, "not a monitor feed of this version (magic, version or size differ)");
  }
}

FeedReader::~FeedReader() {
  if (base_) ::munmap(base_, bytes_);
}

size_t FeedReader::cameraCount() const { return static_cast<const Header*>(base_)->cameras; }

FeedCamera FeedReader::camera(size_t i) const {
  const CamHeader& c = cams(base_)[i];
  FeedCamera f;
  f.name.assign(c.name, strnlen(c.name, sizeof c.name));
  f.width = c.width;
  f.height = c.height;
  f.format = static_cast<PixelFormat>(c.format);
  return f;
}

void FeedReader::heartbeat(double period_s) {
  auto* h = static_cast<Header*>(base_);
  h->period_ns.store(static_cast<int64_t>(period_s * 1e9), std::memory_order_relaxed);
  h->heartbeat_ns.store(nowNs(), std::memory_order_release);
}

bool FeedReader::latest(size_t i, uint64_t after_count, FeedFrame* out) const {
  if (i >= cameraCount()) return false;
  const CamHeader& c = cams(base_)[i];
  for (int attempt = 0; attempt < 4; ++attempt) {
    const uint32_t slot = c.latest.load(std::memory_order_acquire) & 1;
    // Nothing new: no copy.
    if (c.slots[slot].seq.load(std::memory_order_acquire) != 0 && c.slots[slot].frame_count <= after_count) return false;
    if (!readSlot(base_, c, slot, out, nullptr)) continue;
    return out->frame_count > after_count;
  }
  return false;
}

bool FeedReader::useLatest(size_t i, uint64_t after_count, const FrameUse& use) const {
  if (i >= cameraCount()) return false;
  const CamHeader& c = cams(base_)[i];
  const uint32_t slot = c.latest.load(std::memory_order_acquire) & 1;
  const SlotMeta& m = c.slots[slot];
  const uint64_t s1 = m.seq.load(std::memory_order_acquire);
  if (s1 == 0 || (s1 & 1) || m.frame_count <= after_count || m.bytes > c.slot_bytes) return false;
  const int w = m.width, h = m.height;
  const auto format = static_cast<PixelFormat>(m.format);
  const uint64_t count = m.frame_count;
  if (static_cast<uint64_t>(w) * h * bytesPerPixel(format) != m.bytes) return false;
  use(slotData(const_cast<void*>(base_), c, slot), w, h, format, count);
  std::atomic_thread_fence(std::memory_order_acquire);
  return m.seq.load(std::memory_order_relaxed) == s1;
}

std::optional<Image> FeedReader::plate(size_t i, uint64_t* version) const {
  if (i >= cameraCount()) return std::nullopt;
  const CamHeader& c = cams(base_)[i];
  for (int attempt = 0; attempt < 4; ++attempt) {
    FeedFrame f;
    uint64_t seq = 0;
    if (!readSlot(base_, c, 2, &f, &seq)) continue;
    if (version) *version = seq;
    return std::move(f.image);
  }
  return std::nullopt;
}

}  // namespace mugen::capture::monitor
