// Framebuffer objects with texture attachments, and reading them back into Images.
#pragma once

#include <vector>

#include "core/gl/texture.h"
#include "core/image.h"

namespace mugen::gl {

enum class DepthAttachment { kNone, kRenderbuffer, kTexture };

struct FramebufferSpec {
  int width = 0, height = 0;
  std::vector<TextureFormat> colors = {TextureFormat::kRgba8};  // may be empty (depth only)
  DepthAttachment depth = DepthAttachment::kRenderbuffer;
  TextureOptions color_options = {};  // filtering when the colours are sampled later
  TextureOptions depth_options = {};  // e.g. depth_compare for a shadow map
  // > 1: multisampled renderbuffers (not samplable; resolve with blitTo, then read the target).
  int samples = 1;
};

// GL's rows go bottom-up; Images go top-down. kGl keeps GL's order (for renders that already
// flipped y in their projection), kImage flips so that row 0 is the top of the picture.
enum class RowOrder { kImage, kGl };

class Framebuffer {
 public:
  Framebuffer() = default;
  // Throws mugen::Error naming the incompleteness status when the driver rejects it.
  explicit Framebuffer(const FramebufferSpec& spec);
  ~Framebuffer();
  // Movable only: the move operations leave copying deleted.
  Framebuffer(Framebuffer&& other) noexcept;
  Framebuffer& operator=(Framebuffer&& other) noexcept;

  // Binds for drawing into all colour attachments and sets the viewport to the whole target.
  void bind() const;
  static void bindDefault(int width, int height);

  int width() const { return spec_.width; }
  int height() const { return spec_.height; }
  const Texture2D& color(int i) const { return colors_.at(i); }
  const Texture2D& depthTexture() const { return depth_tex_; }  // kTexture only

  // Copies colour attachment `src` into `dst`'s attachment `dst_attachment` (same size), the way
  // a multisampled target is resolved. Depth is not copied.
  void blitTo(const Framebuffer& dst, int src = 0, int dst_attachment = 0) const;

  // The same, as a raw copy (glCopyImageSubData): formats and sample counts must match. Much
  // cheaper than a blit on a software rasteriser, which draws a blit as a textured quad.
  void copyTo(const Framebuffer& dst, int src = 0, int dst_attachment = 0) const;

  // RGB8 of colour attachment i (formats with fewer channels read as zero-filled channels).
  Image readRgb8(int attachment = 0, RowOrder order = RowOrder::kImage) const;
  // The red channel of attachment i as Mono8.
  Image readMono8(int attachment = 0, RowOrder order = RowOrder::kImage) const;
  // The depth buffer values in [0, 1] (needs a depth attachment).
  std::vector<float> readDepth(RowOrder order = RowOrder::kImage) const;

 private:
  void readInto(int attachment, unsigned int format, unsigned int type, int bytes_per_pixel,
                RowOrder order, uint8_t* out) const;
  FramebufferSpec spec_;
  unsigned int fbo_ = 0, depth_rb_ = 0;
  std::vector<unsigned int> color_rbs_;  // multisampled colour attachments
  std::vector<Texture2D> colors_;
  Texture2D depth_tex_;
};

// One triangle covering the viewport for full-screen passes. It has no vertex buffers: the pass's
// vertex shader makes the positions from gl_VertexID (0, 1, 2 -> (-1,-1), (3,-1), (-1,3)). It
// owns an empty vertex array because the core profile draws nothing without one.
class FullscreenTriangle {
 public:
  FullscreenTriangle();
  ~FullscreenTriangle();
  FullscreenTriangle(const FullscreenTriangle&) = delete;
  FullscreenTriangle& operator=(const FullscreenTriangle&) = delete;
  void draw() const;
  // The matching vertex shader (GLSL 410), with `out vec2 v_uv` in [0,1]^2.
  static const char* vertexShader();

 private:
  unsigned int vao_ = 0;
};

}  // namespace mugen::gl
