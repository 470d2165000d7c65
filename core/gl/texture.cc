#include "core/gl/texture.h"

#include <cmath>

#include "core/error.h"
#include "core/gl/gl.h"

namespace mugen::gl {

namespace {

struct FormatInfo {
  GLenum internal, format, type;
  int channels;
};

FormatInfo formatInfo(TextureFormat f) {
  switch (f) {
    case TextureFormat::kRgba8: return {GL_RGBA8, GL_RGBA, GL_UNSIGNED_BYTE, 4};
    case TextureFormat::kRgb8: return {GL_RGB8, GL_RGB, GL_UNSIGNED_BYTE, 3};
    case TextureFormat::kR8: return {GL_R8, GL_RED, GL_UNSIGNED_BYTE, 1};
    case TextureFormat::kRg32f: return {GL_RG32F, GL_RG, GL_FLOAT, 2};
    case TextureFormat::kR32f: return {GL_R32F, GL_RED, GL_FLOAT, 1};
    case TextureFormat::kDepth32f:
      return {GL_DEPTH_COMPONENT32F, GL_DEPTH_COMPONENT, GL_FLOAT, 1};
  }
  return {GL_RGBA8, GL_RGBA, GL_UNSIGNED_BYTE, 4};
}

int mipLevels(int w, int h) {
  return 1 + static_cast<int>(std::floor(std::log2(std::max(w, h))));
}

GLuint makeTexture(int width, int height, TextureFormat format, const TextureOptions& o,
                   const void* pixels) {
  MUGEN_CHECK(width > 0 && height > 0 && width <= 16384 && height <= 16384, "texture",
              "size " << width << "x" << height << " out of range");
  const FormatInfo fi = formatInfo(format);
  GLuint id = 0;
  glGenTextures(1, &id);
  glBindTexture(GL_TEXTURE_2D, id);
  const int levels = o.mipmaps ? mipLevels(width, height) : 1;
  glTexStorage2D(GL_TEXTURE_2D, levels, fi.internal, width, height);
  if (pixels) {
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, width, height, fi.format, fi.type, pixels);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    if (o.mipmaps) glGenerateMipmap(GL_TEXTURE_2D);
  }
  const GLint mag = o.linear ? GL_LINEAR : GL_NEAREST;
  const GLint min = !o.mipmaps ? mag
                    : o.linear ? (o.trilinear ? GL_LINEAR_MIPMAP_LINEAR : GL_LINEAR_MIPMAP_NEAREST)
                               : GL_NEAREST_MIPMAP_NEAREST;
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, mag);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, min);
  const GLint wrap = o.repeat ? GL_REPEAT : GL_CLAMP_TO_EDGE;
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, wrap);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, wrap);
  if (format == TextureFormat::kDepth32f && o.depth_compare) {
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_MODE, GL_COMPARE_REF_TO_TEXTURE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_FUNC, GL_LEQUAL);
  }
  if (o.anisotropy > 1) {
    GLfloat max_aniso = 1;
    glGetFloatv(GL_MAX_TEXTURE_MAX_ANISOTROPY, &max_aniso);
    glGetError();  // not every driver knows the enum; anisotropy is a nicety
    if (max_aniso > 1)
      glTexParameterf(GL_TEXTURE_2D, GL_TEXTURE_MAX_ANISOTROPY, std::min(o.anisotropy, max_aniso));
    glGetError();
  }
  glBindTexture(GL_TEXTURE_2D, 0);
  checkError("texture " + std::to_string(width) + "x" + std::to_string(height));
  return id;
}

}  // namespace

Texture2D::Texture2D(int width, int height, TextureFormat format, const TextureOptions& options)
    : id_(makeTexture(width, height, format, options, nullptr)),
      width_(width),
      height_(height),
      format_(format) {}

Texture2D Texture2D::fromImage(const Image& image, const TextureOptions& options) {
  const int channels = image.format == PixelFormat::kMono8 ? 1 : 3;
  const size_t expected = static_cast<size_t>(image.width) * image.height * channels;
  MUGEN_CHECK(!image.empty() && image.data.size() == expected, "texture from image",
              "image " << image.width << "x" << image.height << " has " << image.data.size()
                       << " bytes, expected " << expected);
  Texture2D t;
  t.width_ = image.width;
  t.height_ = image.height;
  if (image.format == PixelFormat::kMono8) {
    t.format_ = TextureFormat::kR8;
    t.id_ = makeTexture(image.width, image.height, t.format_, options, image.data.data());
  } else {
    MUGEN_CHECK(image.format == PixelFormat::kRgb8, "texture from image",
                "pixel format " << static_cast<int>(image.format)
                                << " (convert with toRgb8 first; textures take RGB8 or Mono8)");
    t.format_ = TextureFormat::kRgb8;
    t.id_ = makeTexture(image.width, image.height, t.format_, options, image.data.data());
  }
  return t;
}

Texture2D Texture2D::fromFloats(int width, int height, TextureFormat format,
                                const std::vector<float>& data, const TextureOptions& options) {
  const FormatInfo fi = formatInfo(format);
  MUGEN_CHECK(fi.type == GL_FLOAT, "texture from floats", "format is not a float format");
  MUGEN_CHECK(data.size() == static_cast<size_t>(width) * height * fi.channels,
              "texture from floats",
              data.size() << " floats for " << width << "x" << height << "x" << fi.channels);
  Texture2D t;
  t.width_ = width;
  t.height_ = height;
  t.format_ = format;
  t.id_ = makeTexture(width, height, format, options, data.data());
  return t;
}

Texture2D::~Texture2D() {
  if (id_) glDeleteTextures(1, &id_);
}

Texture2D::Texture2D(Texture2D&& o) noexcept { *this = std::move(o); }

Texture2D& Texture2D::operator=(Texture2D&& o) noexcept {
  if (this != &o) {
    if (id_) glDeleteTextures(1, &id_);
    id_ = o.id_;
    width_ = o.width_;
    height_ = o.height_;
    format_ = o.format_;
    o.id_ = 0;
  }
  return *this;
}

void Texture2D::bind(int unit) const {
  glActiveTexture(GL_TEXTURE0 + unit);
  glBindTexture(GL_TEXTURE_2D, id_);
}

}  // namespace mugen::gl
