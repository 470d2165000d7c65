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

}  // namespace

Framebuffer::Framebuffer(const FramebufferSpec& spec) : spec_(spec) {
  const std::string where =
      "framebuffer " + std::to_string(spec.width) + "x" + std::to_string(spec.height);
  MUGEN_CHECK(spec.width > 0 && spec.height > 0, where, "size must be positive");
  MUGEN_CHECK(spec.colors.size() <= 8, where, "at most 8 colour attachments");
  glGenFramebuffers(1, &fbo_);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  std::vector<GLenum> draw_buffers;
  for (size_t i = 0; i < spec.colors.size(); ++i) {
    MUGEN_CHECK(spec.colors[i] != TextureFormat::kDepth32f, where,
                "colour attachment " << i << " cannot be a depth format");
    colors_.emplace_back(spec.width, spec.height, spec.colors[i], spec.color_options);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0 + i, GL_TEXTURE_2D,
                           colors_.back().id(), 0);
    draw_buffers.push_back(GL_COLOR_ATTACHMENT0 + i);
  }
  if (spec.depth == DepthAttachment::kRenderbuffer) {
    glGenRenderbuffers(1, &depth_rb_);
    glBindRenderbuffer(GL_RENDERBUFFER, depth_rb_);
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
    throw Error(where, std::string("the driver rejects it: ") + statusName(status));
  }
  checkError(where);
}

Framebuffer::~Framebuffer() {
  if (fbo_) glDeleteFramebuffers(1, &fbo_);
  if (depth_rb_) glDeleteRenderbuffers(1, &depth_rb_);
}

Framebuffer::Framebuffer(Framebuffer&& o) noexcept { *this = std::move(o); }

Framebuffer& Framebuffer::operator=(Framebuffer&& o) noexcept {
  if (this != &o) {
    if (fbo_) glDeleteFramebuffers(1, &fbo_);
    if (depth_rb_) glDeleteRenderbuffers(1, &depth_rb_);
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

Image Framebuffer::readRgb8(int attachment, RowOrder order) const {
  MUGEN_CHECK(attachment >= 0 && attachment < static_cast<int>(colors_.size()),
              "framebuffer readback", "no colour attachment " << attachment);
  Image img;
  img.width = spec_.width;
  img.height = spec_.height;
  img.format = PixelFormat::kRgb8;
  img.data.resize(static_cast<size_t>(img.width) * img.height * 3);
  readInto(attachment, GL_RGB, GL_UNSIGNED_BYTE, 3, order, img.data.data());
  return img;
}

Image Framebuffer::readMono8(int attachment, RowOrder order) const {
  MUGEN_CHECK(attachment >= 0 && attachment < static_cast<int>(colors_.size()),
              "framebuffer readback", "no colour attachment " << attachment);
  Image img;
  img.width = spec_.width;
  img.height = spec_.height;
  img.format = PixelFormat::kMono8;
  img.data.resize(static_cast<size_t>(img.width) * img.height);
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
