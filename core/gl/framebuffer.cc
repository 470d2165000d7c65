#include "core/gl/framebuffer.h"

#include <cstring>

#include "core/error.h"
#include "core/gl/gl.h"

namespace mugen::gl {

namespace {

const char* statusName(GLenum s) {
  switch (s) {
    case GL_FRAMEBUFFER_UNDEFINED: return "GL_FRAMEBUFFER_UNDEFINED";
    case GL_FRAMEBUFFER_INCOMPLETE_ATTACHMENT: return "GL_FRAMEBUFFER_INCOMPLETE_ATTACHMENT";
    case GL_FRAMEBUFFER_INCOMPLETE_MISSING_ATTACHMENT:
      return "GL_FRAMEBUFFER_INCOMPLETE_MISSING_ATTACHMENT";
    case GL_FRAMEBUFFER_UNSUPPORTED: return "GL_FRAMEBUFFER_UNSUPPORTED";
    case GL_FRAMEBUFFER_INCOMPLETE_MULTISAMPLE: return "GL_FRAMEBUFFER_INCOMPLETE_MULTISAMPLE";
    default: return "incomplete";
  }
}

void flipRows(uint8_t* data, int height, size_t row_bytes) {
  std::vector<uint8_t> tmp(row_bytes);
  for (int y = 0; y < height / 2; ++y) {
    uint8_t* a = data + y * row_bytes;
    uint8_t* b = data + (height - 1 - y) * row_bytes;
    std::memcpy(tmp.data(), a, row_bytes);
    std::memcpy(a, b, row_bytes);
    std::memcpy(b, tmp.data(), row_bytes);
  }
}

// Attachment `src` of `n_src` to `dst` of `n_dst` (a blit or copy, named by `what`) exist.
void checkAttachmentPair(const char* what, int src, int n_src, int dst, int n_dst) {
  MUGEN_CHECK(src >= 0 && src < n_src && dst >= 0 && dst < n_dst, what,
              "attachment " << src << " -> " << dst << " of " << n_src << " -> " << n_dst);
}

// The image a readback of colour attachment `attachment` (of `count`) fills, sized for it.
Image readbackImage(int attachment, size_t count, int width, int height, PixelFormat format) {
  MUGEN_CHECK(attachment >= 0 && attachment < static_cast<int>(count), "framebuffer readback",
              "no colour attachment " << attachment);
  Image img{width, height, format, {}};
  img.data.resize(img.expectedSize());
  return img;
}

}  // namespace

Framebuffer::Framebuffer(const FramebufferSpec& spec) : spec_(spec) {
  const std::string where =
      "framebuffer " + std::to_string(spec.width) + "x" + std::to_string(spec.height);
  MUGEN_CHECK(spec.width > 0 && spec.height > 0, where, "size must be positive");
  MUGEN_CHECK(spec.colors.size() <= 8, where, "at most 8 colour attachments");
  MUGEN_CHECK(spec.samples >= 1 && spec.samples <= 32, where, "samples " << spec.samples);
  const bool ms = spec.samples > 1;
  MUGEN_CHECK(!ms || spec.depth != DepthAttachment::kTexture, where,
              "a multisampled depth attachment is a renderbuffer, not a texture");
  if (ms) {
    GLint max_samples = 0;
    glGetIntegerv(GL_MAX_SAMPLES, &max_samples);
    MUGEN_CHECK(spec.samples <= max_samples, where,
                spec.samples << " samples asked, the driver offers " << max_samples);
  }
  glGenFramebuffers(1, &fbo_);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  std::vector<GLenum> draw_buffers;
  for (size_t i = 0; i < spec.colors.size(); ++i) {
    MUGEN_CHECK(spec.colors[i] != TextureFormat::kDepth32f, where,
                "colour attachment " << i << " cannot be a depth format");
    if (ms) {
      static const GLenum kInternal[] = {GL_RGBA8, GL_RGB8, GL_R8, GL_RG32F, GL_R32F};
      GLuint rb = 0;
      glGenRenderbuffers(1, &rb);
      glBindRenderbuffer(GL_RENDERBUFFER, rb);
      glRenderbufferStorageMultisample(GL_RENDERBUFFER, spec.samples,
                                       kInternal[static_cast<int>(spec.colors[i])], spec.width,
                                       spec.height);
      glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0 + i, GL_RENDERBUFFER, rb);
      color_rbs_.push_back(rb);
    } else {
      colors_.emplace_back(spec.width, spec.height, spec.colors[i], spec.color_options);
      glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0 + i, GL_TEXTURE_2D,
                             colors_.back().id(), 0);
    }
    draw_buffers.push_back(GL_COLOR_ATTACHMENT0 + i);
  }
  if (spec.depth == DepthAttachment::kRenderbuffer) {
    glGenRenderbuffers(1, &depth_rb_);
    glBindRenderbuffer(GL_RENDERBUFFER, depth_rb_);
    if (ms)
      glRenderbufferStorageMultisample(GL_RENDERBUFFER, spec.samples, GL_DEPTH_COMPONENT32F,
                                       spec.width, spec.height);
    else
      glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT32F, spec.width, spec.height);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_rb_);
  } else if (spec.depth == DepthAttachment::kTexture) {
    depth_tex_ = Texture2D(spec.width, spec.height, TextureFormat::kDepth32f, spec.depth_options);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, depth_tex_.id(),
                           0);
  }
  if (draw_buffers.empty()) {
    glDrawBuffer(GL_NONE);
    glReadBuffer(GL_NONE);
  } else {
    glDrawBuffers(static_cast<GLsizei>(draw_buffers.size()), draw_buffers.data());
  }
  const GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  if (status != GL_FRAMEBUFFER_COMPLETE) {
    glDeleteFramebuffers(1, &fbo_);
    fbo_ = 0;
    for (GLuint rb : color_rbs_) glDeleteRenderbuffers(1, &rb);
    color_rbs_.clear();
    throw Error(where, std::string("the driver rejects it: ") + statusName(status));
  }
  checkError(where);
}

Framebuffer::~Framebuffer() {
  if (fbo_) glDeleteFramebuffers(1, &fbo_);
  if (depth_rb_) glDeleteRenderbuffers(1, &depth_rb_);
  for (GLuint rb : color_rbs_) glDeleteRenderbuffers(1, &rb);
}

Framebuffer::Framebuffer(Framebuffer&& o) noexcept { *this = std::move(o); }

Framebuffer& Framebuffer::operator=(Framebuffer&& o) noexcept {
  if (this != &o) {
    if (fbo_) glDeleteFramebuffers(1, &fbo_);
    if (depth_rb_) glDeleteRenderbuffers(1, &depth_rb_);
    for (GLuint rb : color_rbs_) glDeleteRenderbuffers(1, &rb);
    color_rbs_ = std::move(o.color_rbs_);
    o.color_rbs_.clear();
    spec_ = o.spec_;
    fbo_ = o.fbo_;
    depth_rb_ = o.depth_rb_;
    colors_ = std::move(o.colors_);
    depth_tex_ = std::move(o.depth_tex_);
    o.fbo_ = 0;
    o.depth_rb_ = 0;
  }
  return *this;
}

void Framebuffer::bind() const {
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  glViewport(0, 0, spec_.width, spec_.height);
}

void Framebuffer::bindDefault(int width, int height) {
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  glViewport(0, 0, width, height);
}

void Framebuffer::readInto(int attachment, unsigned int format, unsigned int type,
                           int bytes_per_pixel, RowOrder order, uint8_t* out) const {
  MUGEN_CHECK(spec_.samples == 1, "framebuffer readback",
              "a multisampled framebuffer cannot be read: blitTo a single-sampled one first");
  glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo_);
  if (format != GL_DEPTH_COMPONENT) glReadBuffer(GL_COLOR_ATTACHMENT0 + attachment);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, spec_.width, spec_.height, format, type, out);
  glPixelStorei(GL_PACK_ALIGNMENT, 4);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
  checkError("framebuffer readback");
  if (order == RowOrder::kImage)
    flipRows(out, spec_.height, static_cast<size_t>(spec_.width) * bytes_per_pixel);
}

void Framebuffer::blitTo(const Framebuffer& dst, int src, int dst_attachment) const {
  const int n_src = static_cast<int>(spec_.colors.size());
  const int n_dst = static_cast<int>(dst.spec_.colors.size());
  checkAttachmentPair("framebuffer blit", src, n_src, dst_attachment, n_dst);
  MUGEN_CHECK(dst.spec_.width == spec_.width && dst.spec_.height == spec_.height,
              "framebuffer blit",
              "sizes differ: " << spec_.width << "x" << spec_.height << " -> "
                               << dst.spec_.width << "x" << dst.spec_.height);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo_);
  glReadBuffer(GL_COLOR_ATTACHMENT0 + src);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, dst.fbo_);
  // Draw into the one target attachment only, then restore the target's full set.
  std::vector<GLenum> bufs(n_dst, GL_NONE);
  bufs[dst_attachment] = GL_COLOR_ATTACHMENT0 + dst_attachment;
  glDrawBuffers(n_dst, bufs.data());
  glBlitFramebuffer(0, 0, spec_.width, spec_.height, 0, 0, spec_.width, spec_.height,
                    GL_COLOR_BUFFER_BIT, GL_NEAREST);
  for (int i = 0; i < n_dst; ++i) bufs[i] = GL_COLOR_ATTACHMENT0 + i;
  glDrawBuffers(n_dst, bufs.data());
  glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
  checkError("framebuffer blit");
}

void Framebuffer::copyTo(const Framebuffer& dst, int src, int dst_attachment) const {
  checkAttachmentPair("framebuffer copy", src, static_cast<int>(spec_.colors.size()), dst_attachment,
                      static_cast<int>(dst.spec_.colors.size()));
  MUGEN_CHECK(dst.spec_.width == spec_.width && dst.spec_.height == spec_.height &&
                  dst.spec_.samples == spec_.samples &&
                  dst.spec_.colors[dst_attachment] == spec_.colors[src],
              "framebuffer copy", "size, samples or format differ");
  auto object = [](const Framebuffer& f, int i, GLuint* id, GLenum* target) {
    if (f.spec_.samples > 1) {
      *id = f.color_rbs_[i];
      *target = GL_RENDERBUFFER;
    } else {
      *id = f.colors_[i].id();
      *target = GL_TEXTURE_2D;
    }
  };
  GLuint sid, did;
  GLenum starget, dtarget;
  object(*this, src, &sid, &starget);
  object(dst, dst_attachment, &did, &dtarget);
  glCopyImageSubData(sid, starget, 0, 0, 0, 0, did, dtarget, 0, 0, 0, 0, spec_.width,
                     spec_.height, 1);
  checkError("framebuffer copy");
}

Image Framebuffer::readRgb8(int attachment, RowOrder order) const {
  Image img = readbackImage(attachment, colors_.size(), spec_.width, spec_.height, PixelFormat::kRgb8);
  const size_t n = static_cast<size_t>(img.width) * img.height;
  if (spec_.colors[attachment] == TextureFormat::kRgba8) {
    // Reading the attachment's own layout is a copy; asking GL for RGB makes Mesa convert on
    // the rasteriser (a blit pass). Packing RGBA to RGB here is cheaper.
    std::vector<uint8_t> rgba(n * 4);
    readInto(attachment, GL_RGBA, GL_UNSIGNED_BYTE, 4, order, rgba.data());
    for (size_t i = 0; i < n; ++i) {
      img.data[3 * i] = rgba[4 * i];
      img.data[3 * i + 1] = rgba[4 * i + 1];
      img.data[3 * i + 2] = rgba[4 * i + 2];
    }
  } else {
    readInto(attachment, GL_RGB, GL_UNSIGNED_BYTE, 3, order, img.data.data());
  }
  return img;
}

Image Framebuffer::readMono8(int attachment, RowOrder order) const {
  Image img = readbackImage(attachment, colors_.size(), spec_.width, spec_.height, PixelFormat::kMono8);
  readInto(attachment, GL_RED, GL_UNSIGNED_BYTE, 1, order, img.data.data());
  return img;
}

std::vector<float> Framebuffer::readDepth(RowOrder order) const {
  MUGEN_CHECK(spec_.depth != DepthAttachment::kNone, "framebuffer readback",
              "no depth attachment");
  std::vector<float> d(static_cast<size_t>(spec_.width) * spec_.height);
  readInto(0, GL_DEPTH_COMPONENT, GL_FLOAT, 4, order, reinterpret_cast<uint8_t*>(d.data()));
  return d;
}

FullscreenTriangle::FullscreenTriangle() { glGenVertexArrays(1, &vao_); }

FullscreenTriangle::~FullscreenTriangle() {
  if (vao_) glDeleteVertexArrays(1, &vao_);
}

void FullscreenTriangle::draw() const {
  glBindVertexArray(vao_);
  glDrawArrays(GL_TRIANGLES, 0, 3);
  glBindVertexArray(0);
}

const char* FullscreenTriangle::vertexShader() {
  return R"(#version 410 core
out vec2 v_uv;
void main() {
  vec2 p = vec2(float((gl_VertexID & 1) << 2) - 1.0, float((gl_VertexID & 2) << 1) - 1.0);
  v_uv = p * 0.5 + 0.5;
  gl_Position = vec4(p, 0.0, 1.0);
}
)";
}

}  // namespace mugen::gl
