// 2D textures: from an Image (RGB8, mono), from float data (lookup tables such as a lens-distortion
// remap), or empty as a render target.
#pragma once

#include <vector>

#include "core/image.h"

namespace mugen::gl {

enum class TextureFormat {
  kRgba8,    // colour render target / images
  kRgb8,
  kR8,
  kRg32f,    // two floats per texel, e.g. a remap table
  kR32f,
  kDepth32f,  // depth attachment; samplable, with compare mode for shadow maps
};

struct TextureOptions {
  bool mipmaps = false;   // minify from mip levels (for textures seen at grazing angles)
  bool trilinear = true;  // blend two mip levels; false: the nearest level (about half the cost
                          // on a software rasteriser)
  bool repeat = false;    // GL_REPEAT, else clamp to edge
  bool linear = true;     // bilinear, else nearest
  bool depth_compare = false;  // kDepth32f only: sampler2DShadow with hardware PCF
  float anisotropy = 1;   // > 1: anisotropic filtering where the driver offers it
};

class Texture2D {
 public:
  Texture2D() = default;
  // Uninitialised storage of the given format (render target).
  Texture2D(int width, int height, TextureFormat format, const TextureOptions& options = {});
  ~Texture2D();
  Texture2D(Texture2D&& other) noexcept;
  Texture2D& operator=(Texture2D&& other) noexcept;
  Texture2D(const Texture2D&) = delete;
  Texture2D& operator=(const Texture2D&) = delete;

  // RGB8 or Mono8 image (other formats are converted to RGB8); row 0 of the image is t = 0.
  static Texture2D fromImage(const Image& image, const TextureOptions& options = {});
  // width*height*channels floats, channels from the format (kRg32f: 2, kR32f: 1).
  static Texture2D fromFloats(int width, int height, TextureFormat format,
                              const std::vector<float>& data, const TextureOptions& options = {});

  void bind(int unit) const;
  unsigned int id() const { return id_; }
  int width() const { return width_; }
  int height() const { return height_; }
  TextureFormat format() const { return format_; }
  bool valid() const { return id_ != 0; }

 private:
  unsigned int id_ = 0;
  int width_ = 0, height_ = 0;
  TextureFormat format_ = TextureFormat::kRgba8;
};

}  // namespace mugen::gl
