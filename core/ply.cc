// PLY reading and writing. The reader parses the header into elements and typed properties,
// then walks the body through one value source (binary either endianness, or ASCII tokens), so
// every element the file declares is consumed in order whether mugen uses it or not.
#include <algorithm>
#include <bit>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstring>
#include <memory>
#include <optional>
#include <sstream>

#include "core/error.h"
#include "core/fileio.h"
#include "core/mesh.h"

namespace mugen {
namespace {

enum class PlyType { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

std::optional<PlyType> parseType(const std::string& s) {
  if (s == "char" || s == "int8") return PlyType::kInt8;
  if (s == "uchar" || s == "uint8") return PlyType::kUint8;
  if (s == "short" || s == "int16") return PlyType::kInt16;
  if (s == "ushort" || s == "uint16") return PlyType::kUint16;
  if (s == "int" || s == "int32") return PlyType::kInt32;
  if (s == "uint" || s == "uint32") return PlyType::kUint32;
  if (s == "float" || s == "float32") return PlyType::kFloat32;
  if (s == "double" || s == "float64") return PlyType::kFloat64;
  return std::nullopt;
}

size_t typeSize(PlyType t) {
  switch (t) {
    case PlyType::kInt8:
    case PlyType::kUint8: return 1;
    case PlyType::kInt16:
    case PlyType::kUint16: return 2;
    case PlyType::kInt32:
    case PlyType::kUint32:
    case PlyType::kFloat32: return 4;
    case PlyType::kFloat64: return 8;
  }
  return 0;
}

bool isFloatType(PlyType t) { return t == PlyType::kFloat32 || t == PlyType::kFloat64; }

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::kFloat32;  // the item type for a list
  bool is_list = false;
  PlyType count_type = PlyType::kUint8;
};

struct PlyElement {
  std::string name;
  uint64_t count = 0;
  std::vector<PlyProperty> props;
  int find(const std::string& n) const {
    for (size_t i = 0; i < props.size(); ++i)
      if (props[i].name == n) return int(i);
    return -1;
  }
};

enum class Encoding { kAscii, kBinaryLE, kBinaryBE };

struct PlyHeader {
  Encoding encoding = Encoding::kAscii;
  std::vector<PlyElement> elements;
  size_t body_offset = 0;
  int body_line = 0;  // line number of the first body line (ASCII)
};

std::vector<std::string> splitWords(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> w;
  for (std::string s; in >> s;) w.push_back(s);
  return w;
}

PlyHeader parseHeader(const std::vector<uint8_t>& bytes, const std::string& path) {
  PlyHeader h;
  size_t pos = 0;
  int line_no = 0;
  bool saw_format = false;
  auto where = [&](int line) { return path + " line " + std::to_string(line); };
  for (;;) {
    if (pos >= bytes.size())
      throw Error(where(line_no), line_no == 0 ? "empty file, not a PLY file"
                                               : "file ends inside the header (no end_header)");
    const auto* begin = bytes.data() + pos;
    const auto* nl = static_cast<const uint8_t*>(std::memchr(begin, '\n', bytes.size() - pos));
    if (!nl)
      throw Error(where(line_no + 1), "file ends inside the header (no end_header)");
    std::string line(reinterpret_cast<const char*>(begin), size_t(nl - begin));
    if (!line.empty() && line.back() == '\r') line.pop_back();
    pos = size_t(nl - bytes.data()) + 1;
    ++line_no;
    if (line_no == 1) {
      if (line != "ply") throw Error(where(1), "not a PLY file (first line is not 'ply')");
      continue;
    }
    const auto w = splitWords(line);
    if (w.empty()) continue;
    if (w[0] == "comment" || w[0] == "obj_info") continue;
    if (w[0] == "format") {
      if (w.size() != 3) throw Error(where(line_no), "malformed format line '" + line + "'");
      if (w[1] == "ascii") h.encoding = Encoding::kAscii;
      else if (w[1] == "binary_little_endian") h.encoding = Encoding::kBinaryLE;
      else if (w[1] == "binary_big_endian") h.encoding = Encoding::kBinaryBE;
      else throw Error(where(line_no), "unknown PLY format '" + w[1] + "'");
      if (w[2] != "1.0") throw Error(where(line_no), "unsupported PLY version '" + w[2] + "'");
      saw_format = true;
    } else if (w[0] == "element") {
      if (w.size() != 3) throw Error(where(line_no), "malformed element line '" + line + "'");
      PlyElement e;
      e.name = w[1];
      uint64_t count = 0;
      const auto r = std::from_chars(w[2].data(), w[2].data() + w[2].size(), count);
      if (r.ec != std::errc() || r.ptr != w[2].data() + w[2].size())
        throw Error(where(line_no), "element '" + e.name + "' count '" + w[2] +
                                        "' is not a non-negative integer");
      e.count = count;
      h.elements.push_back(std::move(e));
    } else if (w[0] == "property") {
      if (h.elements.empty())
        throw Error(where(line_no), "property before any element");
      PlyProperty p;
      if (w.size() == 5 && w[1] == "list") {
        const auto ct = parseType(w[2]);
        const auto it = parseType(w[3]);
        if (!ct || isFloatType(*ct))
          throw Error(where(line_no), "list count type '" + w[2] + "' is not an integer type");
        if (!it) throw Error(where(line_no), "unknown property type '" + w[3] + "'");
        p.is_list = true;
        p.count_type = *ct;
        p.type = *it;
        p.name = w[4];
      } else if (w.size() == 3 && w[1] != "list") {
        const auto t = parseType(w[1]);
        if (!t) throw Error(where(line_no), "unknown property type '" + w[1] + "'");
        p.type = *t;
        p.name = w[2];
      } else {
        throw Error(where(line_no), "malformed property line '" + line + "'");
      }
      h.elements.back().props.push_back(std::move(p));
    } else if (w[0] == "end_header") {
      if (!saw_format) throw Error(where(line_no), "header has no format line");
      h.body_offset = pos;
      h.body_line = line_no + 1;
      return h;
    } else {
      throw Error(where(line_no), "unknown header keyword '" + w[0] + "'");
    }
  }
}

// Names the value being read, for errors only: built into text only when one is thrown, so
// reading a large mesh does not format a string per value.
struct Field {
  const std::string& element;
  uint64_t index;
  const std::string& property;
  const char* part;  // "", "count", "item", "vertex index"
  std::string str() const {
    std::string s = element + " " + std::to_string(index) + " property '" + property + "'";
    if (*part) s += std::string(" ") + part;
    return s;
  }
};

// A position in the body, for errors that refer back to where a value started.
struct Mark {
  size_t pos;
  int line;
};

// One value at a time from the body, in file order.
class ValueSource {
 public:
  virtual ~ValueSource() = default;
  virtual double next(PlyType t, const Field& f) = 0;
  virtual Mark mark() const = 0;
  virtual std::string whereAt(Mark m) const = 0;
  std::string where() const { return whereAt(mark()); }
  virtual size_t remainingBytes() const = 0;
};

class BinarySource : public ValueSource {
 public:
  BinarySource(const std::vector<uint8_t>& b, size_t pos, std::string path, bool big_endian)
      : b_(b), pos_(pos), path_(std::move(path)), swap_(big_endian) {}

  double next(PlyType t, const Field& f) override {
    const size_t n = typeSize(t);
    if (n > b_.size() - pos_)
      throw Error(where(), f.str() + ": file ends (truncated; needs " + std::to_string(n) +
                               " bytes, " + std::to_string(b_.size() - pos_) + " remain)");
    uint8_t raw[8];
    std::memcpy(raw, b_.data() + pos_, n);
    if (swap_) std::reverse(raw, raw + n);
    pos_ += n;
    switch (t) {
      case PlyType::kInt8: return double(int8_t(raw[0]));
      case PlyType::kUint8: return double(raw[0]);
      case PlyType::kInt16: return double(load<int16_t>(raw));
      case PlyType::kUint16: return double(load<uint16_t>(raw));
      case PlyType::kInt32: return double(load<int32_t>(raw));
      case PlyType::kUint32: return double(load<uint32_t>(raw));
      case PlyType::kFloat32: return double(load<float>(raw));
      case PlyType::kFloat64: return load<double>(raw);
    }
    return 0;
  }
  Mark mark() const override { return {pos_, 0}; }
  std::string whereAt(Mark m) const override { return atOffset(path_, m.pos); }
  size_t remainingBytes() const override { return b_.size() - pos_; }

 private:
  template <typename T>
  static T load(const uint8_t* raw) {
    T v;
    std::memcpy(&v, raw, sizeof(T));
    return v;
  }
  const std::vector<uint8_t>& b_;
  size_t pos_;
  std::string path_;
  bool swap_;
};

class AsciiSource : public ValueSource {
 public:
  AsciiSource(const std::vector<uint8_t>& b, size_t pos, std::string path, int line)
      : b_(b), pos_(pos), path_(std::move(path)), line_(line) {
    skipSpace();
  }

  double next(PlyType t, const Field& f) override {
    if (pos_ >= b_.size()) throw Error(where(), f.str() + ": file ends (truncated)");
    const char* begin = reinterpret_cast<const char*>(b_.data() + pos_);
    size_t len = 0;
    while (pos_ + len < b_.size() && !std::isspace(b_[pos_ + len])) ++len;
    const std::string_view tok(begin, len);
    double v = 0;
    const auto r = std::from_chars(begin, begin + len, v);
    if (r.ec != std::errc() || r.ptr != begin + len)
      throw Error(where(), f.str() + ": '" + std::string(tok.substr(0, 40)) + "' is not a number");
    if (!isFloatType(t) && v != std::floor(v))
      throw Error(where(), f.str() + ": '" + std::string(tok.substr(0, 40)) +
                               "' is not an integer");
    pos_ += len;
    skipSpace();  // so where() names the line of the next value
    return v;
  }
  Mark mark() const override { return {pos_, line_}; }
  std::string whereAt(Mark m) const override { return path_ + " line " + std::to_string(m.line); }
  size_t remainingBytes() const override { return b_.size() - pos_; }

 private:
  void skipSpace() {
    while (pos_ < b_.size() && std::isspace(b_[pos_])) {
      if (b_[pos_] == '\n') ++line_;
      ++pos_;
    }
  }
  const std::vector<uint8_t>& b_;
  size_t pos_;
  std::string path_;
  int line_;
};

uint8_t colourChannel(double v, PlyType t) {
  double c = v;
  if (isFloatType(t)) c = v * 255.0;
  else if (t == PlyType::kUint16 || t == PlyType::kInt16) c = v / 257.0;
  if (!(c >= 0)) c = 0;  // also NaN
  if (c > 255) c = 255;
  return uint8_t(std::lround(c));
}

void readVertices(ValueSource& src, const PlyElement& e, Mesh& mesh) {
  const int ix = e.find("x"), iy = e.find("y"), iz = e.find("z");
  if (ix < 0 || iy < 0 || iz < 0)
    throw Error(src.where(), "vertex element lacks one of the properties x, y, z");
  const int inx = e.find("nx"), iny = e.find("ny"), inz = e.find("nz");
  const bool has_normals = inx >= 0 && iny >= 0 && inz >= 0;
  int ir = e.find("red"), ig = e.find("green"), ib = e.find("blue");
  if (ir < 0 && ig < 0 && ib < 0) {
    ir = e.find("diffuse_red"), ig = e.find("diffuse_green"), ib = e.find("diffuse_blue");
  }
  const bool has_colors = ir >= 0 && ig >= 0 && ib >= 0;
  for (const auto& p : e.props)
    if (p.is_list && (p.name == "x" || p.name == "y" || p.name == "z"))
      throw Error(src.where(), "vertex property '" + p.name + "' is a list");
  if (e.count > 0xFFFFFFFFull)
    throw Error(src.where(), "vertex count " + std::to_string(e.count) + " exceeds 2^32-1");
  // Never reserve more than the body could hold (a corrupted count must not allocate gigabytes).
  const size_t cap = std::min<uint64_t>(e.count, src.remainingBytes() / std::max<size_t>(1, e.props.size()) + 1);
  mesh.positions.reserve(cap);
  if (has_normals) mesh.normals.reserve(cap);
  if (has_colors) mesh.colors.reserve(cap);
  std::vector<double> vals(e.props.size());
  for (uint64_t i = 0; i < e.count; ++i) {
    for (size_t k = 0; k < e.props.size(); ++k) {
      const PlyProperty& p = e.props[k];
      if (p.is_list) {
        const Mark at = src.mark();
        const double n = src.next(p.count_type, {e.name, i, p.name, "count"});
        if (n < 0) throw Error(src.whereAt(at), Field{e.name, i, p.name, "count"}.str() + " is negative");
        for (double j = 0; j < n; ++j) src.next(p.type, {e.name, i, p.name, "item"});
        vals[k] = 0;
      } else {
        vals[k] = src.next(p.type, {e.name, i, p.name, ""});
      }
    }
    mesh.positions.emplace_back(float(vals[ix]), float(vals[iy]), float(vals[iz]));
    if (has_normals) mesh.normals.emplace_back(float(vals[inx]), float(vals[iny]), float(vals[inz]));
    if (has_colors)
      mesh.colors.push_back({colourChannel(vals[ir], e.props[ir].type),
                             colourChannel(vals[ig], e.props[ig].type),
                             colourChannel(vals[ib], e.props[ib].type)});
  }
}

void readFaces(ValueSource& src, const PlyElement& e, uint64_t vertex_count, Mesh& mesh) {
  int iv = e.find("vertex_indices");
  if (iv < 0) iv = e.find("vertex_index");
  if (iv < 0) throw Error(src.where(), "face element has no vertex_indices property");
  if (!e.props[iv].is_list)
    throw Error(src.where(), "face property '" + e.props[iv].name + "' is not a list");
  if (isFloatType(e.props[iv].type))
    throw Error(src.where(), "face property '" + e.props[iv].name + "' has a floating-point type");
  mesh.triangles.reserve(std::min<uint64_t>(e.count, src.remainingBytes() / 4 + 1));
  std::vector<uint32_t> poly;
  for (uint64_t i = 0; i < e.count; ++i) {
    for (size_t k = 0; k < e.props.size(); ++k) {
      const PlyProperty& p = e.props[k];
      if (!p.is_list) {
        src.next(p.type, {e.name, i, p.name, ""});
        continue;
      }
      const Mark count_at = src.mark();
      const double n = src.next(p.count_type, {e.name, i, p.name, "count"});
      if (int(k) != iv) {
        if (n < 0) throw Error(src.whereAt(count_at), Field{e.name, i, p.name, "count"}.str() + " is negative");
        for (double j = 0; j < n; ++j) src.next(p.type, {e.name, i, p.name, "item"});
        continue;
      }
      if (n < 3)
        throw Error(src.whereAt(count_at), "face " + std::to_string(i) + " has " +
                                               std::to_string(int64_t(n)) +
                                               " vertices; a face needs at least 3");
      poly.clear();
      for (double j = 0; j < n; ++j) {
        const Mark at = src.mark();
        const double v = src.next(p.type, {e.name, i, p.name, "vertex index"});
        if (v < 0 || v >= double(vertex_count))
          throw Error(src.whereAt(at), "face " + std::to_string(i) + " vertex index " +
                                           std::to_string(int64_t(v)) + " is out of range (" +
                                           std::to_string(vertex_count) + " vertices)");
        poly.push_back(uint32_t(v));
      }
      for (size_t j = 1; j + 1 < poly.size(); ++j) mesh.triangles.push_back({poly[0], poly[j], poly[j + 1]});
    }
  }
}

void skipElement(ValueSource& src, const PlyElement& e) {
  for (uint64_t i = 0; i < e.count; ++i)
    for (const auto& p : e.props) {
      if (p.is_list) {
        const Mark at = src.mark();
        const double n = src.next(p.count_type, {e.name, i, p.name, "count"});
        if (n < 0) throw Error(src.whereAt(at), Field{e.name, i, p.name, "count"}.str() + " is negative");
        for (double j = 0; j < n; ++j) src.next(p.type, {e.name, i, p.name, "item"});
      } else {
        src.next(p.type, {e.name, i, p.name, ""});
      }
    }
}

void appendFloat(std::string& out, float v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v);  // shortest round-trip form
  out.append(buf, r.ptr);
}

void appendUint(std::string& out, uint32_t v) {
  char buf[16];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v);
  out.append(buf, r.ptr);
}

}  // namespace

Mesh readPly(const std::string& path) {
  const std::vector<uint8_t> bytes = readFileBytes(path);
  const PlyHeader h = parseHeader(bytes, path);
  std::unique_ptr<ValueSource> src;
  if (h.encoding == Encoding::kAscii)
    src = std::make_unique<AsciiSource>(bytes, h.body_offset, path, h.body_line);
  else
    src = std::make_unique<BinarySource>(bytes, h.body_offset, path,
                                         h.encoding == Encoding::kBinaryBE);
  const PlyElement* vertex = nullptr;
  for (const auto& e : h.elements)
    if (e.name == "vertex") vertex = &e;
  if (!vertex) throw Error(path, "PLY header declares no vertex element");
  Mesh mesh;
  for (const auto& e : h.elements) {
    if (&e == vertex) readVertices(*src, e, mesh);
    else if (e.name == "face") readFaces(*src, e, vertex->count, mesh);
    else skipElement(*src, e);
  }
  mesh.validate(path);
  return mesh;
}

void writePly(const std::string& path, const Mesh& mesh, PlyFormat format) {
  static_assert(std::endian::native == std::endian::little, "binary PLY is written with memcpy");
  mesh.validate(path);
  MUGEN_CHECK(mesh.vertexCount() <= 0x7FFFFFFFu, path,
              "mesh has " << mesh.vertexCount() << " vertices; PLY int indices hold 2^31-1");
  const bool normals = !mesh.normals.empty();
  const bool colors = !mesh.colors.empty();
  const bool ascii = format == PlyFormat::kAscii;
  std::string out;
  out += "ply\n";
  out += ascii ? "format ascii 1.0\n" : "format binary_little_endian 1.0\n";
  out += "comment written by mugen\n";
  out += "element vertex " + std::to_string(mesh.vertexCount()) + "\n";
  out += "property float x\nproperty float y\nproperty float z\n";
  if (normals) out += "property float nx\nproperty float ny\nproperty float nz\n";
  if (colors) out += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  out += "element face " + std::to_string(mesh.triangleCount()) + "\n";
  out += "property list uchar int vertex_indices\n";
  out += "end_header\n";
  if (ascii) {
    out.reserve(out.size() + mesh.vertexCount() * 48 + mesh.triangleCount() * 24);
    for (size_t i = 0; i < mesh.vertexCount(); ++i) {
      for (int k = 0; k < 3; ++k) {
        if (k) out += ' ';
        appendFloat(out, mesh.positions[i][k]);
      }
      if (normals)
        for (int k = 0; k < 3; ++k) {
          out += ' ';
          appendFloat(out, mesh.normals[i][k]);
        }
      if (colors)
        for (int k = 0; k < 3; ++k) {
          out += ' ';
          appendUint(out, mesh.colors[i][k]);
        }
      out += '\n';
    }
    for (const Triangle& t : mesh.triangles) {
      out += '3';
      for (uint32_t v : t) {
        out += ' ';
        appendUint(out, v);
      }
      out += '\n';
    }
  } else {
    const size_t vsize = 12 + (normals ? 12 : 0) + (colors ? 3 : 0);
    size_t at = out.size();
    out.resize(at + mesh.vertexCount() * vsize + mesh.triangleCount() * 13);
    char* p = out.data() + at;
    for (size_t i = 0; i < mesh.vertexCount(); ++i) {
      std::memcpy(p, mesh.positions[i].data(), 12), p += 12;
      if (normals) std::memcpy(p, mesh.normals[i].data(), 12), p += 12;
      if (colors) std::memcpy(p, mesh.colors[i].data(), 3), p += 3;
    }
    for (const Triangle& t : mesh.triangles) {
      *p++ = 3;
      for (uint32_t v : t) {
        const int32_t iv = int32_t(v);  // the header says int; validate() bounds v by the count
        std::memcpy(p, &iv, 4), p += 4;
      }
    }
  }
  writeFileAtomic(path, out);
}

}  // namespace mugen
