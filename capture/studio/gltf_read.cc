// glTF 2.0 -> GltfAsset. Every index and byte range from the file is checked before use, so a
// corrupt asset gives a mugen::Error naming the file and the element, never a crash.
#define TINYGLTF_NO_STB_IMAGE_WRITE
#define TINYGLTF_NO_EXTERNAL_IMAGE
#include <tiny_gltf.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <optional>

#include "capture/studio/gltf_asset.h"
#include "core/error.h"

namespace mugen::studio {
namespace {

namespace tg = tinygltf;

// ---- colour -------------------------------------------------------------------------------

double srgbToLinear(double c) {
  return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
}
uint8_t linearToSrgb8(double c) {
  c = std::clamp(c, 0.0, 1.0);
  const double s = c <= 0.0031308 ? c * 12.92 : 1.055 * std::pow(c, 1 / 2.4) - 0.055;
  return static_cast<uint8_t>(std::lround(s * 255));
}
const std::array<double, 256>& srgbTable() {
  static const std::array<double, 256> table = [] {
    std::array<double, 256> t{};
    for (int i = 0; i < 256; ++i) t[i] = srgbToLinear(i / 255.0);
    return t;
  }();
  return table;
}

// ---- accessors ----------------------------------------------------------------------------

struct AccessorData {
  std::vector<double> values;  // count * components, normalised integers mapped to [0,1]/[-1,1]
  int components = 0;
  size_t count = 0;
  double at(size_t i, int k) const { return values[i * components + k]; }
};

class Reader {
 public:
  Reader(const tg::Model& model, std::string path) : m_(model), path_(std::move(path)) {}

  [[noreturn]] void fail(const std::string& what, const std::string& why) const {
    throw Error(path_ + ": " + what, why);
  }

  AccessorData accessor(int index, const std::string& what) const {
    const std::string where = "accessor " + std::to_string(index) + " (" + what + ")";
    if (index < 0 || index >= static_cast<int>(m_.accessors.size()))
      fail(where, "no such accessor (the file has " + std::to_string(m_.accessors.size()) + ")");
    const tg::Accessor& a = m_.accessors[index];
    AccessorData out;
    out.components = tg::GetNumComponentsInType(static_cast<uint32_t>(a.type));
    const int csize = tg::GetComponentSizeInBytes(static_cast<uint32_t>(a.componentType));
    if (out.components <= 0) fail(where, "unknown accessor type " + std::to_string(a.type));
    if (csize <= 0 || a.componentType == TINYGLTF_COMPONENT_TYPE_DOUBLE)
      fail(where, "unknown component type " + std::to_string(a.componentType));
    if (a.type >= TINYGLTF_TYPE_MAT2 && a.type <= TINYGLTF_TYPE_MAT4 && csize != 4)
      fail(where, "matrices of non-float components are not supported");
    // Check the byte range before allocating: a corrupt count must not ask for gigabytes.
    if (a.bufferView >= 0) {
      checkRange(a.bufferView, a.byteOffset, 0, csize * out.components, a.count, where);
    } else if (a.count > (1u << 24)) {
      fail(where, "implausible count " + std::to_string(a.count) + " without a buffer view");
    }
    out.count = a.count;
    out.values.assign(out.count * out.components, 0.0);
    if (a.bufferView >= 0)
      readView(a.bufferView, a.byteOffset, 0, a.componentType, a.normalized, out.components,
               out.count, where, out.values.data());
    if (a.sparse.isSparse) applySparse(a, where, &out);
    return out;
  }

 private:
  // The bytes `count` elements of `elem` bytes from `offset` in buffer view `view` span lie in
  // the view, and the view in its buffer; returns the view's byte stride (or elem).
  size_t checkRange(int view, size_t offset, size_t stride, size_t elem, size_t count,
                    const std::string& where) const {
    if (view < 0 || view >= static_cast<int>(m_.bufferViews.size()))
      fail(where, "no buffer view " + std::to_string(view));
    const tg::BufferView& bv = m_.bufferViews[view];
    if (bv.buffer < 0 || bv.buffer >= static_cast<int>(m_.buffers.size()))
      fail(where, "buffer view " + std::to_string(view) + " names no buffer");
    const std::vector<unsigned char>& buf = m_.buffers[bv.buffer].data;
    if (bv.byteOffset > buf.size() || bv.byteLength > buf.size() - bv.byteOffset)
      fail(where, "buffer view " + std::to_string(view) + " (bytes " +
                      std::to_string(bv.byteOffset) + ".." +
                      std::to_string(bv.byteOffset + bv.byteLength) + ") runs past buffer " +
                      std::to_string(bv.buffer) + " of " + std::to_string(buf.size()) +
                      " bytes (truncated file?)");
    if (stride == 0) stride = bv.byteStride ? bv.byteStride : elem;
    if (count > 0 && (offset > bv.byteLength || (count - 1) > (bv.byteLength - offset) / stride ||
                      (count - 1) * stride + elem > bv.byteLength - offset))
      fail(where, std::to_string(count) + " elements of " + std::to_string(elem) +
                      " bytes from offset " + std::to_string(offset) + " do not fit buffer view " +
                      std::to_string(view) + " of " + std::to_string(bv.byteLength) + " bytes");
    return stride;
  }

  // count elements of `comps` components from buffer view `view`, starting `offset` bytes in;
  // `stride` 0 takes the view's byteStride (or tight packing).
  void readView(int view, size_t offset, size_t stride, int ctype, bool normalized, int comps,
                size_t count, const std::string& where, double* dst) const {
    const size_t csize = tg::GetComponentSizeInBytes(static_cast<uint32_t>(ctype));
    stride = checkRange(view, offset, stride, csize * comps, count, where);
    const tg::BufferView& bv = m_.bufferViews[view];
    const unsigned char* base = m_.buffers[bv.buffer].data.data() + bv.byteOffset + offset;
    for (size_t i = 0; i < count; ++i)
      for (int k = 0; k < comps; ++k)
        dst[i * comps + k] = component(base + i * stride + k * csize, ctype, normalized);
  }

  static double component(const unsigned char* p, int ctype, bool normalized) {
    auto load = [p](auto v) {
      std::memcpy(&v, p, sizeof(v));
      return v;
    };
    // A normalised 8- or 16-bit integer is its value over the type's maximum, at least -1.
    auto small = [&](auto v) {
      const double d = load(v);
      return normalized ? std::max(d / std::numeric_limits<decltype(v)>::max(), -1.0) : d;
    };
    switch (ctype) {
      case TINYGLTF_COMPONENT_TYPE_FLOAT: return load(float{});
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return small(uint8_t{});
      case TINYGLTF_COMPONENT_TYPE_BYTE: return small(int8_t{});
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return small(uint16_t{});
      case TINYGLTF_COMPONENT_TYPE_SHORT: return small(int16_t{});
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: return load(uint32_t{});
      case TINYGLTF_COMPONENT_TYPE_INT: return load(int32_t{});
    }
    return 0;
  }

  void applySparse(const tg::Accessor& a, const std::string& where, AccessorData* out) const {
    const size_t n = a.sparse.count < 0 ? 0 : static_cast<size_t>(a.sparse.count);
    if (n > out->count) fail(where, "sparse count exceeds the accessor's count");
    std::vector<double> idx(n), vals(n * out->components);
    readView(a.sparse.indices.bufferView, a.sparse.indices.byteOffset,
             tg::GetComponentSizeInBytes(a.sparse.indices.componentType),
             a.sparse.indices.componentType, false, 1, n, where + " sparse indices", idx.data());
    readView(a.sparse.values.bufferView, a.sparse.values.byteOffset, 0, a.componentType,
             a.normalized, out->components, n, where + " sparse values", vals.data());
    for (size_t i = 0; i < n; ++i) {
      const size_t e = static_cast<size_t>(idx[i]);
      if (idx[i] < 0 || e >= out->count) fail(where, "sparse index out of range");
      std::copy_n(&vals[i * out->components], out->components, &out->values[e * out->components]);
    }
  }

  const tg::Model& m_;
  std::string path_;
};

// ---- model pieces -------------------------------------------------------------------------

Image toRgb8Texture(const tg::Image& img, const std::vector<double>& factor,
                    const std::string& path, int index) {
  const std::string where = path + ": image " + std::to_string(index);
  if (img.width <= 0 || img.height <= 0 || img.component < 1 || img.component > 4)
    throw Error(where, "image could not be decoded (" + img.mimeType + ")");
  const size_t bytes_per = img.bits == 16 ? 2 : 1;
  if (img.image.size() < static_cast<size_t>(img.width) * img.height * img.component * bytes_per)
    throw Error(where, "decoded image is shorter than its size");
  const auto& lin = srgbTable();
  // Bake the base colour factor into the texture (in linear light, as glTF multiplies), so
  // the renderer's texture and the vertex colours agree.
  std::array<uint8_t, 256> lut[3];
  for (int c = 0; c < 3; ++c)
    for (int i = 0; i < 256; ++i) lut[c][i] = linearToSrgb8(lin[i] * factor[c]);
  Image out;
  out.width = img.width;
  out.height = img.height;
  out.format = PixelFormat::kRgb8;
  out.data.resize(out.expectedSize());
  const size_t n = static_cast<size_t>(img.width) * img.height;
  for (size_t p = 0; p < n; ++p) {
    for (int c = 0; c < 3; ++c) {
      const int src = img.component >= 3 ? c : 0;  // grey (+alpha) replicates
      const size_t at = (p * img.component + src) * bytes_per + (bytes_per - 1);  // high byte
      out.data[p * 3 + c] = lut[c][img.image[at]];
    }
  }
  return out;
}

// Bilinear lookup with REPEAT wrapping (the glTF default; the assets we meet use it).
std::array<double, 3> sampleLinear(const Image& tex, const Eigen::Vector2f& uv) {
  const auto& lin = srgbTable();
  const double x = uv.x() * tex.width - 0.5, y = uv.y() * tex.height - 0.5;
  const double fx = std::floor(x), fy = std::floor(y);
  const double ax = x - fx, ay = y - fy;
  auto wrap = [](long v, int n) { return static_cast<int>(((v % n) + n) % n); };
  std::array<double, 3> acc{0, 0, 0};
  for (int dy = 0; dy < 2; ++dy)
    for (int dx = 0; dx < 2; ++dx) {
      const int px = wrap(static_cast<long>(fx) + dx, tex.width);
      const int py = wrap(static_cast<long>(fy) + dy, tex.height);
      const double w = (dx ? ax : 1 - ax) * (dy ? ay : 1 - ay);
      const uint8_t* p = &tex.data[(static_cast<size_t>(py) * tex.width + px) * 3];
      for (int c = 0; c < 3; ++c) acc[c] += w * lin[p[c]];
    }
  return acc;
}

std::vector<Eigen::Vector3f> vec3s(const AccessorData& d, size_t expect, const Reader& r,
                                   const std::string& what) {
  if (d.components != 3) r.fail(what, "expected VEC3, got " + std::to_string(d.components));
  if (d.count != expect)
    r.fail(what, std::to_string(d.count) + " elements for " + std::to_string(expect) +
                     " vertices");
  std::vector<Eigen::Vector3f> out(d.count);
  for (size_t i = 0; i < d.count; ++i)
    out[i] = Eigen::Vector3f(float(d.at(i, 0)), float(d.at(i, 1)), float(d.at(i, 2)));
  return out;
}

std::vector<Triangle> triangleList(const std::vector<uint32_t>& idx, int mode) {
  std::vector<Triangle> tris;
  if (mode == TINYGLTF_MODE_TRIANGLES) {
    for (size_t i = 0; i + 2 < idx.size(); i += 3) tris.push_back({idx[i], idx[i + 1], idx[i + 2]});
  } else if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
    for (size_t i = 0; i + 2 < idx.size(); ++i)
      tris.push_back(i % 2 ? Triangle{idx[i + 1], idx[i], idx[i + 2]}
                           : Triangle{idx[i], idx[i + 1], idx[i + 2]});
  } else if (mode == TINYGLTF_MODE_TRIANGLE_FAN) {
    for (size_t i = 1; i + 1 < idx.size(); ++i) tris.push_back({idx[0], idx[i], idx[i + 1]});
  }
  std::erase_if(tris, [](const Triangle& t) { return t[0] == t[1] || t[1] == t[2] || t[0] == t[2]; });
  return tris;
}

GltfPrimitive readPrimitive(const tg::Model& m, const tg::Primitive& p, const Reader& r,
                            const std::vector<GltfMaterial>& materials,
                            const std::vector<int>& material_texcoord, const std::string& what) {
  GltfPrimitive out;
  auto attr = [&](const char* name) {
    auto it = p.attributes.find(name);
    return it == p.attributes.end() ? -1 : it->second;
  };
  const int pos = attr("POSITION");
  if (pos < 0) r.fail(what, "primitive has no POSITION");
  const AccessorData pd = r.accessor(pos, what + " POSITION");
  const size_t n = pd.count;
  out.positions = vec3s(pd, n, r, what + " POSITION");
  for (const auto& v : out.positions)
    if (!v.allFinite()) r.fail(what + " POSITION", "non-finite vertex position");
  if (attr("NORMAL") >= 0) out.normals = vec3s(r.accessor(attr("NORMAL"), what + " NORMAL"), n, r, what + " NORMAL");

  if (p.material >= static_cast<int>(materials.size()))
    r.fail(what, "material " + std::to_string(p.material) + " does not exist");
  out.material = p.material;
  const GltfMaterial* mat = p.material >= 0 ? &materials[p.material] : nullptr;
  const int texcoord = p.material >= 0 ? material_texcoord[p.material] : -1;

  // Colour: texture (or base factor) x COLOR_0, in linear light.
  std::vector<std::array<double, 3>> lin(n, {1, 1, 1});
  if (mat && !mat->texture.empty() && texcoord >= 0 &&
      attr(("TEXCOORD_" + std::to_string(texcoord)).c_str()) >= 0) {
    const std::string name = "TEXCOORD_" + std::to_string(texcoord);
    const AccessorData uv = r.accessor(attr(name.c_str()), what + " " + name);
    if (uv.components != 2 || uv.count != n) r.fail(what + " " + name, "expected one VEC2 per vertex");
    out.uvs.resize(n);
    for (size_t i = 0; i < n; ++i) {
      out.uvs[i] = Eigen::Vector2f(float(uv.at(i, 0)), float(uv.at(i, 1)));
      lin[i] = sampleLinear(mat->texture, out.uvs[i]);
    }
  } else if (mat) {
    const auto& t = srgbTable();
    for (auto& c : lin) c = {t[mat->base_color[0]], t[mat->base_color[1]], t[mat->base_color[2]]};
  }
  if (attr("COLOR_0") >= 0) {
    const AccessorData c = r.accessor(attr("COLOR_0"), what + " COLOR_0");
    if (c.count != n || c.components < 3) r.fail(what + " COLOR_0", "expected one RGB(A) per vertex");
    for (size_t i = 0; i < n; ++i)
      for (int k = 0; k < 3; ++k) lin[i][k] *= c.at(i, k);
  }
  out.colors.resize(n);
  for (size_t i = 0; i < n; ++i)
    out.colors[i] = {linearToSrgb8(lin[i][0]), linearToSrgb8(lin[i][1]), linearToSrgb8(lin[i][2])};

  if (attr("JOINTS_0") >= 0 && attr("WEIGHTS_0") >= 0) {
    const AccessorData j = r.accessor(attr("JOINTS_0"), what + " JOINTS_0");
    const AccessorData w = r.accessor(attr("WEIGHTS_0"), what + " WEIGHTS_0");
    if (j.components != 4 || w.components != 4 || j.count != n || w.count != n)
      r.fail(what, "JOINTS_0/WEIGHTS_0 must be one VEC4 per vertex");
    out.skin.joints.resize(n);
    out.skin.weights.resize(n);
    for (size_t i = 0; i < n; ++i)
      for (int k = 0; k < 4; ++k) {
        const double ji = j.at(i, k);
        if (ji < 0 || ji > 65535) r.fail(what + " JOINTS_0", "joint index out of range");
        out.skin.joints[i][k] = static_cast<uint16_t>(ji);
        out.skin.weights[i][k] = static_cast<float>(w.at(i, k));
      }
  }

  for (size_t t = 0; t < p.targets.size(); ++t) {
    GltfMorphTarget target;
    const std::string tw = what + " target " + std::to_string(t);
    auto it = p.targets[t].find("POSITION");
    if (it != p.targets[t].end()) target.positions = vec3s(r.accessor(it->second, tw), n, r, tw);
    it = p.targets[t].find("NORMAL");
    if (it != p.targets[t].end() && !out.normals.empty())
      target.normals = vec3s(r.accessor(it->second, tw), n, r, tw);
    out.targets.push_back(std::move(target));
  }

  std::vector<uint32_t> idx;
  if (p.indices >= 0) {
    const AccessorData id = r.accessor(p.indices, what + " indices");
    if (id.components != 1) r.fail(what + " indices", "indices must be scalars");
    idx.resize(id.count);
    for (size_t i = 0; i < id.count; ++i) {
      if (id.values[i] < 0 || id.values[i] >= n)
        r.fail(what + " indices", "index " + std::to_string(id.values[i]) + " at " +
                                      std::to_string(i) + " exceeds " + std::to_string(n) + " vertices");
      idx[i] = static_cast<uint32_t>(id.values[i]);
    }
  } else {
    idx.resize(n);
    for (size_t i = 0; i < n; ++i) idx[i] = static_cast<uint32_t>(i);
  }
  out.triangles = triangleList(idx, p.mode < 0 ? TINYGLTF_MODE_TRIANGLES : p.mode);
  return out;
}

std::string readAll(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw Error(path, "no such file");
  if (std::filesystem::is_directory(path, ec)) throw Error(path, "is a directory, not a glTF file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path, "cannot open for reading");
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (bytes.empty()) throw Error(path, "file is empty");
  return bytes;
}

void buildHierarchy(const tg::Model& m, const Reader& r, GltfAsset* a) {
  const int count = static_cast<int>(m.nodes.size());
  for (int i = 0; i < count; ++i)
    for (int c : m.nodes[i].children) {
      if (c < 0 || c >= count) r.fail("node " + std::to_string(i), "child " + std::to_string(c) + " does not exist");
      if (a->nodes[c].parent >= 0 || c == i)
        r.fail("node " + std::to_string(c), "has more than one parent (the hierarchy must be a forest)");
      a->nodes[c].parent = i;
      a->nodes[i].children.push_back(c);
    }
  // A cycle would leave nodes with no root above them.
  for (int i = 0; i < count; ++i) {
    int steps = 0;
    for (int p = i; p >= 0; p = a->nodes[p].parent)
      if (++steps > count) r.fail("node " + std::to_string(i), "the hierarchy has a cycle");
  }
  std::vector<int> roots;
  const int scene = m.defaultScene >= 0 ? m.defaultScene : (m.scenes.empty() ? -1 : 0);
  if (scene >= static_cast<int>(m.scenes.size())) r.fail("scene", "default scene does not exist");
  if (scene >= 0) {
    roots = m.scenes[scene].nodes;
  } else {
    for (int i = 0; i < count; ++i)
      if (a->nodes[i].parent < 0) roots.push_back(i);
  }
  for (int root : roots)
    if (root < 0 || root >= count) r.fail("scene", "root node " + std::to_string(root) + " does not exist");
  a->scene_roots = roots;
}

}  // namespace

Eigen::Matrix4d composeTrs(const Eigen::Vector3d& t, const Eigen::Quaterniond& r,
                           const Eigen::Vector3d& s) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = r.normalized().toRotationMatrix() * s.asDiagonal();
  m.topRightCorner<3, 1>() = t;
  return m;
}

Eigen::Matrix4d localMatrix(const GltfNode& n) {
  return n.has_matrix ? n.matrix : composeTrs(n.translation, n.rotation, n.scale);
}

namespace {

tg::Model parseModel(const std::string& path) {
  const std::string bytes = readAll(path);
  tg::Model model;
  tg::TinyGLTF loader;
  std::string err, warn;
  const std::string base_dir = std::filesystem::path(path).parent_path().string();
  bool ok = false;
  try {
    if (bytes.size() >= 4 && bytes.compare(0, 4, "glTF") == 0) {
      ok = loader.LoadBinaryFromMemory(&model, &err, &warn,
                                       reinterpret_cast<const unsigned char*>(bytes.data()),
                                       static_cast<unsigned int>(bytes.size()), base_dir);
    } else {
      const auto first = bytes.find_first_not_of(" \t\r\n");
      if (first == std::string::npos || bytes[first] != '{')
        throw Error(path, "not a glTF file (neither the binary magic 'glTF' nor a JSON object)");
      ok = loader.LoadASCIIFromString(&model, &err, &warn, bytes.data(),
                                      static_cast<unsigned int>(bytes.size()), base_dir);
    }
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(path, std::string("glTF parse failed: ") + e.what());
  }
  if (!ok) {
    while (!err.empty() && (err.back() == '\n' || err.back() == '\r')) err.pop_back();
    throw Error(path, "glTF parse failed: " + (err.empty() ? std::string("unknown reason") : err));
  }
  return model;
}

// Materials, with each one's base colour texture coordinate set (-1: none) in material_texcoord.
void readMaterials(const tg::Model& model, const Reader& r, const std::string& path, GltfAsset* a,
                   std::vector<int>* material_texcoord) {
  for (size_t i = 0; i < model.materials.size(); ++i) {
    const tg::Material& mm = model.materials[i];
    GltfMaterial mat;
    mat.name = mm.name;
    std::vector<double> f = mm.pbrMetallicRoughness.baseColorFactor;
    if (f.size() < 3) f = {1, 1, 1, 1};
    mat.base_color = {linearToSrgb8(f[0]), linearToSrgb8(f[1]), linearToSrgb8(f[2])};
    int texcoord = -1;
    const int tex = mm.pbrMetallicRoughness.baseColorTexture.index;
    if (tex >= 0) {
      if (tex >= static_cast<int>(model.textures.size()))
        r.fail("material " + std::to_string(i), "base colour texture " + std::to_string(tex) + " does not exist");
      const int src = model.textures[tex].source;
      if (src >= 0) {
        if (src >= static_cast<int>(model.images.size()))
          r.fail("texture " + std::to_string(tex), "image " + std::to_string(src) + " does not exist");
        mat.texture = toRgb8Texture(model.images[src], f, path, src);
        texcoord = mm.pbrMetallicRoughness.baseColorTexture.texCoord;
      }
    }
    material_texcoord->push_back(texcoord);
    a->materials.push_back(std::move(mat));
  }
}

void readMeshes(const tg::Model& model, const Reader& r, const std::vector<int>& material_texcoord,
                GltfAsset* a) {
  for (size_t mi = 0; mi < model.meshes.size(); ++mi) {
    GltfMesh mesh;
    for (size_t pi = 0; pi < model.meshes[mi].primitives.size(); ++pi) {
      const tg::Primitive& p = model.meshes[mi].primitives[pi];
      const int mode = p.mode < 0 ? TINYGLTF_MODE_TRIANGLES : p.mode;
      if (mode < TINYGLTF_MODE_TRIANGLES) continue;  // points and lines have no surface
      mesh.primitives.push_back(readPrimitive(
          model, p, r, a->materials, material_texcoord,
          "mesh " + std::to_string(mi) + " primitive " + std::to_string(pi)));
    }
    a->meshes.push_back(std::move(mesh));
  }
}

void readNodes(const tg::Model& model, const Reader& r, GltfAsset* a) {
  a->nodes.resize(model.nodes.size());
  for (size_t i = 0; i < model.nodes.size(); ++i) {
    const tg::Node& tn = model.nodes[i];
    GltfNode& n = a->nodes[i];
    const std::string where = "node " + std::to_string(i);
    n.name = tn.name.empty() ? "node" + std::to_string(i) : tn.name;
    if (tn.matrix.size() == 16) {
      n.has_matrix = true;
      for (int k = 0; k < 16; ++k) n.matrix(k % 4, k / 4) = tn.matrix[k];  // column-major
    }
    if (tn.translation.size() == 3) n.translation = {tn.translation[0], tn.translation[1], tn.translation[2]};
    if (tn.rotation.size() == 4)
      n.rotation = Eigen::Quaterniond(tn.rotation[3], tn.rotation[0], tn.rotation[1], tn.rotation[2]);
    if (tn.scale.size() == 3) n.scale = {tn.scale[0], tn.scale[1], tn.scale[2]};
    if (!n.matrix.allFinite() || !n.translation.allFinite() || !n.rotation.coeffs().allFinite() ||
        !n.scale.allFinite())
      r.fail(where, "non-finite transform");
    if (n.rotation.norm() < 1e-12) r.fail(where, "zero rotation quaternion");
    n.rotation.normalize();
    if (tn.mesh >= static_cast<int>(a->meshes.size()))
      r.fail(where, "mesh " + std::to_string(tn.mesh) + " does not exist");
    if (tn.skin >= static_cast<int>(model.skins.size()))
      r.fail(where, "skin " + std::to_string(tn.skin) + " does not exist");
    n.mesh = tn.mesh;
    n.skin = tn.skin;
    n.weights = tn.weights;
    if (n.weights.empty() && n.mesh >= 0) n.weights = model.meshes[n.mesh].weights;
  }
  buildHierarchy(model, r, a);
}

// Skins, after the nodes; skinned primitives must name joints their skin has.
void readSkins(const tg::Model& model, const Reader& r, GltfAsset* a) {
  for (size_t si = 0; si < model.skins.size(); ++si) {
    const tg::Skin& s = model.skins[si];
    const std::string where = "skin " + std::to_string(si);
    GltfSkin skin;
    for (int j : s.joints) {
      if (j < 0 || j >= static_cast<int>(a->nodes.size()))
        r.fail(where, "joint node " + std::to_string(j) + " does not exist");
      skin.joints.push_back(j);
    }
    skin.inverse_bind.assign(skin.joints.size(), Eigen::Matrix4d::Identity());
    if (s.inverseBindMatrices >= 0) {
      const AccessorData ibm = r.accessor(s.inverseBindMatrices, where + " inverseBindMatrices");
      if (ibm.components != 16 || ibm.count < skin.joints.size())
        r.fail(where, "inverseBindMatrices must be one MAT4 per joint");
      for (size_t j = 0; j < skin.joints.size(); ++j)
        for (int k = 0; k < 16; ++k) skin.inverse_bind[j](k % 4, k / 4) = ibm.at(j, k);
    }
    a->skins.push_back(std::move(skin));
  }
  for (const GltfNode& n : a->nodes) {
    if (n.mesh < 0 || n.skin < 0) continue;
    for (const GltfPrimitive& p : a->meshes[n.mesh].primitives)
      for (const auto& js : p.skin.joints)
        for (uint16_t j : js)
          if (j >= a->skins[n.skin].joints.size())
            r.fail("mesh " + std::to_string(n.mesh), "JOINTS_0 names joint " + std::to_string(j) +
                                                         " of a skin with " +
                                                         std::to_string(a->skins[n.skin].joints.size()));
  }
}

// One animation channel; nullopt for one that targets something not ours (an extension).
std::optional<GltfChannel> readChannel(const tg::Animation& ta, const tg::AnimationChannel& tc,
                                       const Reader& r, size_t node_count, const std::string& where) {
  if (tc.target_node < 0) return std::nullopt;  // targets something else (an extension)
  if (tc.target_node >= static_cast<int>(node_count)) r.fail(where, "target node does not exist");
  if (tc.sampler < 0 || tc.sampler >= static_cast<int>(ta.samplers.size()))
    r.fail(where, "sampler " + std::to_string(tc.sampler) + " does not exist");
  const tg::AnimationSampler& ts = ta.samplers[tc.sampler];
  GltfChannel ch;
  ch.node = tc.target_node;
  if (tc.target_path == "translation") ch.path = GltfChannel::Path::kTranslation;
  else if (tc.target_path == "rotation") ch.path = GltfChannel::Path::kRotation;
  else if (tc.target_path == "scale") ch.path = GltfChannel::Path::kScale;
  else if (tc.target_path == "weights") ch.path = GltfChannel::Path::kWeights;
  else return std::nullopt;  // "pointer" and other extension paths are not ours
  if (ts.interpolation.empty() || ts.interpolation == "LINEAR") ch.track.interpolation = Interpolation::kLinear;
  else if (ts.interpolation == "STEP") ch.track.interpolation = Interpolation::kStep;
  else if (ts.interpolation == "CUBICSPLINE") ch.track.interpolation = Interpolation::kCubicSpline;
  else r.fail(where, "unknown interpolation '" + ts.interpolation + "'");
  const AccessorData in = r.accessor(ts.input, where + " input");
  const AccessorData out = r.accessor(ts.output, where + " output");
  if (in.components != 1 || in.count == 0) r.fail(where, "input must be non-empty scalar times");
  for (size_t k = 0; k < in.count; ++k) {
    if (!std::isfinite(in.values[k]) || (k > 0 && in.values[k] < in.values[k - 1]))
      r.fail(where, "key times must be finite and increasing (key " + std::to_string(k) + ")");
  }
  const size_t per_key = ch.track.interpolation == Interpolation::kCubicSpline ? 3 : 1;
  const size_t total = out.values.size();
  if (total % (in.count * per_key) != 0)
    r.fail(where, std::to_string(total) + " output values do not divide into " +
                      std::to_string(in.count) + " keys");
  ch.track.width = static_cast<int>(total / (in.count * per_key));
  const int expect = ch.path == GltfChannel::Path::kRotation ? 4
                     : ch.path == GltfChannel::Path::kWeights ? ch.track.width : 3;
  if (ch.track.width != expect || ch.track.width == 0)
    r.fail(where, "output has " + std::to_string(ch.track.width) + " values per key, expected " +
                      std::to_string(expect));
  ch.track.times = in.values;
  ch.track.values = out.values;
  return ch;
}

void readAnimations(const tg::Model& model, const Reader& r, GltfAsset* a) {
  for (size_t ai = 0; ai < model.animations.size(); ++ai) {
    const tg::Animation& ta = model.animations[ai];
    GltfAnimation anim;
    anim.name = ta.name.empty() ? "animation" + std::to_string(ai) : ta.name;
    for (size_t ci = 0; ci < ta.channels.size(); ++ci) {
      const std::string where = "animation '" + anim.name + "' channel " + std::to_string(ci);
      std::optional<GltfChannel> ch = readChannel(ta, ta.channels[ci], r, a->nodes.size(), where);
      if (!ch) continue;
      anim.duration = std::max(anim.duration, ch->track.endTime());
      anim.channels.push_back(std::move(*ch));
    }
    a->animations.push_back(std::move(anim));
  }
}

}  // namespace

GltfAsset readGltf(const std::string& path) {
  const tg::Model model = parseModel(path);
  const Reader r(model, path);
  GltfAsset a;
  a.path = path;
  // Materials first: primitives resolve their colours through them.
  std::vector<int> material_texcoord;
  readMaterials(model, r, path, &a, &material_texcoord);
  readMeshes(model, r, material_texcoord, &a);
  readNodes(model, r, &a);
  readSkins(model, r, &a);
  readAnimations(model, r, &a);
  return a;
}

}  // namespace mugen::studio
