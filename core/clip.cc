// The clip file: header, frame records, index, footer. Byte layout in docs/formats.md
// ("Clip file"). All integers and floats are little-endian.
#include "core/clip.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>

#include "core/bytes.h"
#include "core/error.h"
#include "core/fileio.h"

namespace mugen {
namespace {

constexpr char kMagic[8] = {'M', 'U', 'G', 'E', 'N', 'C', 'L', 'P'};
constexpr char kFrameTag[4] = {'F', 'R', 'A', 'M'};
constexpr char kIndexTag[4] = {'I', 'N', 'D', 'X'};
constexpr char kFooterMagic[8] = {'M', 'U', 'G', 'E', 'N', 'E', 'N', 'D'};
constexpr uint32_t kMaxNameLength = 4096;
constexpr size_t kHeaderFixed = 32;     // bytes before the name
constexpr size_t kFrameHeaderSize = 64;
constexpr size_t kIndexEntrySize = 16;  // u64 offset, u64 size
constexpr size_t kFooterSize = 24;
constexpr uint32_t kMeshHasNormals = 1, kMeshHasColors = 2;

static_assert(sizeof(Eigen::Vector3f) == 12, "positions are copied as packed float triples");
static_assert(sizeof(Rgb) == 3, "colours are copied as packed byte triples");

std::vector<uint8_t> encodeHeader(const std::string& name, double fps, uint32_t frame_count) {
  bytes::Writer w;
  w.putBytes(kMagic, 8);
  w.put<uint32_t>(ClipWriter::kVersion);
  w.put<uint32_t>(uint32_t(kHeaderFixed + name.size() + 4));
  w.put<double>(fps);
  w.put<uint32_t>(frame_count);
  w.put<uint32_t>(uint32_t(name.size()));
  w.putBytes(name.data(), name.size());
  w.put<uint32_t>(crc32(w.data().data(), w.size()));
  return std::move(w.data());
}

std::vector<uint8_t> encodeMesh(const Mesh& m) {
  bytes::Writer w;
  const uint32_t flags = (m.normals.empty() ? 0 : kMeshHasNormals) |
                         (m.colors.empty() ? 0 : kMeshHasColors);
  w.put<uint32_t>(uint32_t(m.vertexCount()));
  w.put<uint32_t>(uint32_t(m.triangleCount()));
  w.put<uint32_t>(flags);
  w.put<uint32_t>(0);
  w.putBytes(m.positions.data(), m.positions.size() * 12);
  w.putBytes(m.normals.data(), m.normals.size() * 12);
  w.putBytes(m.colors.data(), m.colors.size() * 3);
  w.putBytes(m.triangles.data(), m.triangles.size() * 12);
  return std::move(w.data());
}

std::vector<uint8_t> encodeSkeleton(const Skeleton& s) {
  bytes::Writer w;
  w.put<uint8_t>(s.valid ? 1 : 0);
  for (int k = 0; k < 3; ++k) w.put<uint8_t>(0);
  w.put<uint32_t>(uint32_t(s.nodes.size()));
  w.put<uint32_t>(uint32_t(s.parts.size()));
  w.put<uint32_t>(0);
  for (const auto& n : s.nodes) {
    w.putBytes(n.position.data(), 12);
    w.put<uint8_t>(uint8_t(n.kind));
    for (int k = 0; k < 3; ++k) w.put<uint8_t>(0);
  }
  for (const auto& p : s.parts) {
    w.put<int32_t>(p.start_node);
    w.put<int32_t>(p.end_node);
    w.put<uint32_t>(uint32_t(p.points.size()));
    w.putString(p.label);
    w.putBytes(p.points.data(), p.points.size() * 12);
  }
  return std::move(w.data());
}

// A section's decoder read all of it: bytes left over are an error at their offset.
void expectSectionEnd(const bytes::Reader& r, const char* section) {
  if (!r.atEnd())
    throw Error(atOffset(r.file(), r.offset()), std::string(section) + " section has " +
                                                    std::to_string(r.remaining()) + " bytes after its data");
}

// Fills `v` with `count` packed items of sizeof(T) bytes; checks the size before allocating.
template <typename T>
void readPacked(bytes::Reader& r, std::vector<T>& v, uint64_t count, const char* field) {
  r.needItems(count, sizeof(T), field);
  v.resize(size_t(count));
  const uint8_t* src = r.getBytes(size_t(count) * sizeof(T), field);
  if (count) std::memcpy(static_cast<void*>(v.data()), src, size_t(count) * sizeof(T));
}

Mesh decodeMesh(bytes::Reader& r, const std::string& where) {
  Mesh m;
  const uint32_t nv = r.get<uint32_t>("mesh vertex count");
  const uint32_t nt = r.get<uint32_t>("mesh triangle count");
  const uint64_t flags_at = r.offset();
  const uint32_t flags = r.get<uint32_t>("mesh flags");
  r.get<uint32_t>("mesh reserved");
  if (flags & ~(kMeshHasNormals | kMeshHasColors))
    throw Error(atOffset(r.file(), flags_at), "mesh flags 0x" + std::to_string(flags) +
                                                  " has unknown bits");
  readPacked(r, m.positions, nv, "mesh positions");
  if (flags & kMeshHasNormals) readPacked(r, m.normals, nv, "mesh normals");
  if (flags & kMeshHasColors) readPacked(r, m.colors, nv, "mesh colours");
  readPacked(r, m.triangles, nt, "mesh triangles");
  expectSectionEnd(r, "mesh");
  m.validate(where);
  return m;
}

Skeleton decodeSkeleton(bytes::Reader& r, const std::string& where) {
  Skeleton s;
  const uint8_t valid = r.get<uint8_t>("skeleton valid flag");
  r.getBytes(3, "skeleton reserved");
  const uint32_t nn = r.get<uint32_t>("skeleton node count");
  const uint32_t np = r.get<uint32_t>("skeleton part count");
  r.get<uint32_t>("skeleton reserved");
  if (valid > 1)
    throw Error(where, "skeleton valid flag is " + std::to_string(valid) + ", not 0 or 1");
  s.valid = valid == 1;
  r.needItems(nn, 16, "skeleton nodes");
  s.nodes.resize(nn);
  for (auto& n : s.nodes) {
    std::memcpy(n.position.data(), r.getBytes(12, "skeleton node position"), 12);
    const uint64_t at = r.offset();
    const uint8_t kind = r.get<uint8_t>("skeleton node kind");
    if (kind > uint8_t(SkeletonNode::Kind::kIsolated))
      throw Error(atOffset(r.file(), at), "unknown skeleton node kind " + std::to_string(kind));
    n.kind = SkeletonNode::Kind(kind);
    r.getBytes(3, "skeleton node reserved");
  }
  r.needItems(np, 16, "skeleton parts");
  s.parts.resize(np);
  for (auto& p : s.parts) {
    p.start_node = r.get<int32_t>("skeleton part start node");
    p.end_node = r.get<int32_t>("skeleton part end node");
    const uint32_t npts = r.get<uint32_t>("skeleton part point count");
    p.label = r.getString("skeleton part label", kMaxNameLength);
    readPacked(r, p.points, npts, "skeleton part points");
  }
  expectSectionEnd(r, "skeleton");
  s.validate(where);
  return s;
}

struct FrameHeader {
  uint32_t index = 0;
  double timestamp = 0;
  uint32_t source_frame = 0;
  uint64_t mesh_bytes = 0, skeleton_bytes = 0, volume_bytes = 0;
  uint32_t mesh_crc = 0, skeleton_crc = 0, volume_crc = 0;
};

std::vector<uint8_t> encodeFrameHeader(const FrameHeader& h) {
  bytes::Writer w;
  w.putBytes(kFrameTag, 4);
  w.put<uint32_t>(h.index);
  w.put<double>(h.timestamp);
  w.put<uint32_t>(h.source_frame);
  w.put<uint32_t>(0);
  w.put<uint64_t>(h.mesh_bytes);
  w.put<uint64_t>(h.skeleton_bytes);
  w.put<uint64_t>(h.volume_bytes);
  w.put<uint32_t>(h.mesh_crc);
  w.put<uint32_t>(h.skeleton_crc);
  w.put<uint32_t>(h.volume_crc);
  w.put<uint32_t>(crc32(w.data().data(), w.size()));
  return std::move(w.data());
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Writer

struct ClipWriter::Impl {
  AtomicFile file;
  std::string name;
  double fps;
  std::vector<std::pair<uint64_t, uint64_t>> index;  // frame offset, frame size
  bool finished = false;
  bool failed = false;  // a write threw: the file is inconsistent and must not be finished
  Impl(const std::string& path, std::string n, double f) : file(path), name(std::move(n)), fps(f) {}
};

ClipWriter::ClipWriter(const std::string& path, const std::string& name, double fps) {
  MUGEN_CHECK(std::isfinite(fps) && fps > 0, path, "clip frame rate " << fps << " is not positive");
  MUGEN_CHECK(name.size() <= kMaxNameLength, path,
              "clip name has " << name.size() << " bytes, at most " << kMaxNameLength);
  impl_ = std::make_unique<Impl>(path, name, fps);
  const auto header = encodeHeader(name, fps, 0);
  impl_->file.write(header.data(), header.size());
}

ClipWriter::~ClipWriter() = default;  // AtomicFile removes the temporary file unless committed

void ClipWriter::append(const ClipFrame& frame) {
  Impl& d = *impl_;
  const std::string& path = d.file.path();
  MUGEN_CHECK(!d.finished, path, "append after finish()");
  MUGEN_CHECK(!d.failed, path, "append after a failed write");
  MUGEN_CHECK(d.index.size() < 0xFFFFFFFFu, path, "too many frames");
  const std::string where = path + " frame " + std::to_string(d.index.size());
  frame.mesh.validate(where);
  frame.skeleton.validate(where);
  MUGEN_CHECK(std::isfinite(frame.timestamp), where, "timestamp is not finite");

  const auto mesh = encodeMesh(frame.mesh);
  const auto skel = encodeSkeleton(frame.skeleton);
  FrameHeader h;
  h.index = uint32_t(d.index.size());
  h.timestamp = frame.timestamp;
  h.source_frame = frame.source_frame;
  h.mesh_bytes = mesh.size();
  h.skeleton_bytes = skel.size();
  h.volume_bytes = frame.volume.size();
  h.mesh_crc = crc32(mesh.data(), mesh.size());
  h.skeleton_crc = crc32(skel.data(), skel.size());
  h.volume_crc = crc32(frame.volume.data(), frame.volume.size());
  const auto fh = encodeFrameHeader(h);
  const uint64_t offset = d.file.offset();
  try {
    d.file.write(fh.data(), fh.size());
    d.file.write(mesh.data(), mesh.size());
    d.file.write(skel.data(), skel.size());
    d.file.write(frame.volume.data(), frame.volume.size());
  } catch (...) {
    d.failed = true;
    throw;
  }
  d.index.emplace_back(offset, d.file.offset() - offset);
}

uint32_t ClipWriter::framesWritten() const { return uint32_t(impl_->index.size()); }

void ClipWriter::finish() {
  Impl& d = *impl_;
  const std::string& path = d.file.path();
  MUGEN_CHECK(!d.finished, path, "finish() called twice");
  MUGEN_CHECK(!d.failed, path, "cannot finish after a failed write");
  const uint32_t count = uint32_t(d.index.size());
  const uint64_t index_offset = d.file.offset();
  bytes::Writer w;
  w.putBytes(kIndexTag, 4);
  w.put<uint32_t>(count);
  for (const auto& [off, size] : d.index) {
    w.put<uint64_t>(off);
    w.put<uint64_t>(size);
  }
  w.put<uint32_t>(crc32(w.data().data(), w.size()));
  const size_t footer_at = w.size();
  w.put<uint64_t>(index_offset);
  w.put<uint32_t>(count);
  w.put<uint32_t>(crc32(w.data().data() + footer_at, 12));
  w.putBytes(kFooterMagic, 8);
  d.failed = true;  // until the rename succeeds
  d.file.write(w.data().data(), w.size());
  // The header's frame count is known only now; the header's length does not change.
  const auto header = encodeHeader(d.name, d.fps, count);
  std::FILE* f = d.file.file();
  if (std::fseek(f, 0, SEEK_SET) != 0 || std::fwrite(header.data(), 1, header.size(), f) != header.size())
    throw Error(d.file.tempPath(), std::string("cannot rewrite clip header: ") + std::strerror(errno));
  d.file.commit();
  d.failed = false;
  d.finished = true;
}

// ---------------------------------------------------------------------------------------------
// Reader

struct ClipReader::Impl {
  std::string path;
  int fd = -1;
  uint64_t size = 0;
  ClipInfo info;
  std::vector<std::pair<uint64_t, uint64_t>> index;
  ~Impl() {
    if (fd >= 0) ::close(fd);
  }

  // Reads exactly n bytes at `offset`; pread keeps concurrent calls independent of each other.
  std::vector<uint8_t> readAt(uint64_t offset, uint64_t n, const std::string& what) const {
    if (offset > size || n > size - offset)
      throw Error(atOffset(path, offset), what + ": " + std::to_string(n) +
                                              " bytes run past the end of the file (" +
                                              std::to_string(size) + " bytes)");
    std::vector<uint8_t> buf(n);
    uint64_t done = 0;
    while (done < n) {
      const ssize_t k = ::pread(fd, buf.data() + done, n - done, off_t(offset + done));
      if (k < 0 && errno == EINTR) continue;
      if (k < 0)
        throw Error(atOffset(path, offset + done), what + ": read failed: " + std::strerror(errno));
      if (k == 0) throw Error(atOffset(path, offset + done), what + ": file ends early");
      done += uint64_t(k);
    }
    return buf;
  }

  void checkCrc(const std::vector<uint8_t>& b, uint32_t stored, uint64_t offset,
                const std::string& what) const {
    const uint32_t actual = crc32(b.data(), b.size());
    if (actual != stored) {
      char buf[64];
      std::snprintf(buf, sizeof(buf), "stored 0x%08x, computed 0x%08x", stored, actual);
      throw Error(atOffset(path, offset), what + ": checksum mismatch (" + buf + ")");
    }
  }

  FrameHeader frameHeader(uint32_t i) const {
    if (i >= index.size())
      throw Error(path, "frame " + std::to_string(i) + " is out of range (clip has " +
                            std::to_string(index.size()) + " frames)");
    const auto [off, fsize] = index[i];
    const std::string what = "frame " + std::to_string(i) + " header";
    const auto b = readAt(off, kFrameHeaderSize, what);
    if (std::memcmp(b.data(), kFrameTag, 4) != 0)
      throw Error(atOffset(path, off), what + ": no frame tag 'FRAM' (index points elsewhere)");
    uint32_t stored;
    std::memcpy(&stored, b.data() + 60, 4);
    if (crc32(b.data(), 60) != stored)
      throw Error(atOffset(path, off), what + ": checksum mismatch");
    bytes::Reader r(b.data(), b.size(), path, off);
    r.getBytes(4, "frame tag");
    FrameHeader h;
    h.index = r.get<uint32_t>("frame index");
    h.timestamp = r.get<double>("frame timestamp");
    h.source_frame = r.get<uint32_t>("frame source frame");
    r.get<uint32_t>("frame reserved");
    h.mesh_bytes = r.get<uint64_t>("frame mesh bytes");
    h.skeleton_bytes = r.get<uint64_t>("frame skeleton bytes");
    h.volume_bytes = r.get<uint64_t>("frame volume bytes");
    h.mesh_crc = r.get<uint32_t>("frame mesh crc");
    h.skeleton_crc = r.get<uint32_t>("frame skeleton crc");
    h.volume_crc = r.get<uint32_t>("frame volume crc");
    if (h.index != i)
      throw Error(atOffset(path, off), what + ": record says frame " + std::to_string(h.index));
    // Each size is below the record size, so the sum cannot overflow before the comparison.
    if (h.mesh_bytes > fsize || h.skeleton_bytes > fsize || h.volume_bytes > fsize ||
        kFrameHeaderSize + h.mesh_bytes + h.skeleton_bytes + h.volume_bytes != fsize)
      throw Error(atOffset(path, off), what + ": section sizes do not add up to the record size " +
                                           std::to_string(fsize) + " in the index");
    return h;
  }

  Skeleton skeleton(uint32_t i, const FrameHeader& h) const {
    const uint64_t at = index[i].first + kFrameHeaderSize + h.mesh_bytes;
    const std::string what = "frame " + std::to_string(i) + " skeleton";
    const auto b = readAt(at, h.skeleton_bytes, what);
    checkCrc(b, h.skeleton_crc, at, what);
    const std::string where = path + " frame " + std::to_string(i);
    bytes::Reader r(b.data(), b.size(), where, at);
    return decodeSkeleton(r, where);
  }
};

ClipReader::ClipReader(const std::string& path) : impl_(std::make_unique<Impl>()) {
  Impl& d = *impl_;
  d.path = path;
  d.fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (d.fd < 0) throw Error(path, std::string("cannot open: ") + std::strerror(errno));
  struct stat st;
  if (::fstat(d.fd, &st) != 0) throw Error(path, std::string("cannot stat: ") + std::strerror(errno));
  d.size = uint64_t(st.st_size);

  // Header. Magic and version come first: a future version may lay out the rest differently.
  if (d.size < kHeaderFixed + 4)
    throw Error(atOffset(path, 0), "file has " + std::to_string(d.size) +
                                       " bytes, too short for a clip header");
  auto fixed = d.readAt(0, kHeaderFixed, "clip header");
  if (std::memcmp(fixed.data(), kMagic, 8) != 0)
    throw Error(atOffset(path, 0), "not a mugen clip (wrong magic)");
  bytes::Reader hr(fixed.data(), fixed.size(), path, 0);
  hr.getBytes(8, "magic");
  d.info.version = hr.get<uint32_t>("format version");
  if (d.info.version == 0 || d.info.version > ClipWriter::kVersion)
    throw Error(atOffset(path, 8), "clip format version " + std::to_string(d.info.version) +
                                       " is not supported (this build reads up to " +
                                       std::to_string(ClipWriter::kVersion) + ")");
  const uint32_t header_size = hr.get<uint32_t>("header size");
  d.info.fps = hr.get<double>("frame rate");
  const uint32_t header_count = hr.get<uint32_t>("frame count");
  const uint32_t name_len = hr.get<uint32_t>("name length");
  if (name_len > kMaxNameLength || header_size != kHeaderFixed + name_len + 4)
    throw Error(atOffset(path, 12), "header size " + std::to_string(header_size) +
                                        " and name length " + std::to_string(name_len) +
                                        " are inconsistent");
  const auto header = d.readAt(0, header_size, "clip header");
  uint32_t stored;
  std::memcpy(&stored, header.data() + header_size - 4, 4);
  if (crc32(header.data(), header_size - 4) != stored)
    throw Error(atOffset(path, header_size - 4), "clip header checksum mismatch");
  d.info.name.assign(reinterpret_cast<const char*>(header.data() + kHeaderFixed), name_len);
  if (!(std::isfinite(d.info.fps) && d.info.fps > 0))
    throw Error(atOffset(path, 16), "frame rate " + std::to_string(d.info.fps) + " is not positive");

  // Footer, then the index it points to.
  if (d.size < header_size + 12 + kFooterSize)
    throw Error(atOffset(path, d.size), "file ends before the frame index and footer "
                                        "(truncated, or the writer did not finish)");
  const uint64_t footer_at = d.size - kFooterSize;
  const auto footer = d.readAt(footer_at, kFooterSize, "clip footer");
  if (std::memcmp(footer.data() + 16, kFooterMagic, 8) != 0)
    throw Error(atOffset(path, footer_at), "no clip footer (truncated, or the writer did not finish)");
  std::memcpy(&stored, footer.data() + 12, 4);
  if (crc32(footer.data(), 12) != stored)
    throw Error(atOffset(path, footer_at), "clip footer checksum mismatch");
  bytes::Reader fr(footer.data(), footer.size(), path, footer_at);
  const uint64_t index_offset = fr.get<uint64_t>("index offset");
  const uint32_t count = fr.get<uint32_t>("footer frame count");
  if (index_offset > footer_at)
    throw Error(atOffset(path, footer_at), "index offset " + std::to_string(index_offset) +
                                               " is past the end of the file (footer at " +
                                               std::to_string(footer_at) + ")");
  if (index_offset < header_size)
    throw Error(atOffset(path, footer_at), "index offset " + std::to_string(index_offset) +
                                               " lies inside the header");
  if (count != header_count)
    throw Error(atOffset(path, footer_at), "footer says " + std::to_string(count) +
                                               " frames, header says " +
                                               std::to_string(header_count));
  const uint64_t index_size = 8 + uint64_t(count) * kIndexEntrySize + 4;
  if (index_offset + index_size != footer_at)
    throw Error(atOffset(path, index_offset),
                "index of " + std::to_string(count) + " frames (" + std::to_string(index_size) +
                    " bytes) does not end at the footer (offset " + std::to_string(footer_at) + ")");
  const auto idx = d.readAt(index_offset, index_size, "frame index");
  std::memcpy(&stored, idx.data() + index_size - 4, 4);
  if (std::memcmp(idx.data(), kIndexTag, 4) != 0)
    throw Error(atOffset(path, index_offset), "no index tag 'INDX' where the footer points");
  if (crc32(idx.data(), index_size - 4) != stored)
    throw Error(atOffset(path, index_offset), "frame index checksum mismatch");
  bytes::Reader ir(idx.data(), idx.size(), path, index_offset);
  ir.getBytes(4, "index tag");
  if (ir.get<uint32_t>("index frame count") != count)
    throw Error(atOffset(path, index_offset + 4), "index frame count disagrees with the footer");
  // Frames are contiguous from the header to the index; anything else is a corrupt file.
  uint64_t expect = header_size;
  d.index.resize(count);
  for (uint32_t i = 0; i < count; ++i) {
    const uint64_t entry_at = ir.offset();
    d.index[i].first = ir.get<uint64_t>("index frame offset");
    d.index[i].second = ir.get<uint64_t>("index frame size");
    const auto [off, fsize] = d.index[i];
    if (off != expect || fsize < kFrameHeaderSize || fsize > index_offset - off)
      throw Error(atOffset(path, entry_at),
                  "index entry for frame " + std::to_string(i) + " (offset " +
                      std::to_string(off) + ", size " + std::to_string(fsize) +
                      ") does not fit between the previous frame and the index");
    expect = off + fsize;
  }
  if (expect != index_offset)
    throw Error(atOffset(path, expect), "bytes between the last frame and the index");
  d.info.frame_count = count;
}

ClipReader::~ClipReader() = default;
ClipReader::ClipReader(ClipReader&&) noexcept = default;
ClipReader& ClipReader::operator=(ClipReader&&) noexcept = default;

const ClipInfo& ClipReader::info() const { return impl_->info; }
const std::string& ClipReader::path() const { return impl_->path; }

ClipFrame ClipReader::read(uint32_t i, bool with_volume) const {
  const Impl& d = *impl_;
  const FrameHeader h = d.frameHeader(i);
  ClipFrame f;
  f.timestamp = h.timestamp;
  f.source_frame = h.source_frame;
  const std::string where = d.path + " frame " + std::to_string(i);
  const uint64_t mesh_at = d.index[i].first + kFrameHeaderSize;
  {
    const std::string what = "frame " + std::to_string(i) + " mesh";
    const auto b = d.readAt(mesh_at, h.mesh_bytes, what);
    d.checkCrc(b, h.mesh_crc, mesh_at, what);
    bytes::Reader r(b.data(), b.size(), where, mesh_at);
    f.mesh = decodeMesh(r, where);
  }
  f.skeleton = d.skeleton(i, h);
  if (with_volume) {
    const uint64_t at = mesh_at + h.mesh_bytes + h.skeleton_bytes;
    const std::string what = "frame " + std::to_string(i) + " volume";
    f.volume = d.readAt(at, h.volume_bytes, what);
    d.checkCrc(f.volume, h.volume_crc, at, what);
  }
  return f;
}

Skeleton ClipReader::readSkeleton(uint32_t i) const {
  const FrameHeader h = impl_->frameHeader(i);
  return impl_->skeleton(i, h);
}

}  // namespace mugen
