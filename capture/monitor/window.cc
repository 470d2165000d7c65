#include "capture/monitor/window.h"

#include <GLFW/glfw3.h>

#include <algorithm>

#include "core/gl/context.h"
#include "core/gl/gl.h"

namespace mugen::capture::monitor {

struct MonitorWindow::Impl {
  gl::WindowContext ctx;
  GLuint tex = 0, fbo = 0;
  bool dragging = false;
  double last_x = 0;
  explicit Impl(const gl::WindowOptions& o) : ctx(o) {}
};

MonitorWindow::MonitorWindow(int width, int height) {
  gl::WindowOptions o;
  o.width = width;
  o.height = height;
  o.title = "mugen-capture monitor";
  o.vsync = false;
  impl_ = std::make_unique<Impl>(o);
  impl_->ctx.makeCurrent();
  glGenTextures(1, &impl_->tex);
  glGenFramebuffers(1, &impl_->fbo);
}

MonitorWindow::~MonitorWindow() {
  impl_->ctx.makeCurrent();
  glDeleteFramebuffers(1, &impl_->fbo);
  glDeleteTextures(1, &impl_->tex);
}

void MonitorWindow::show(const Image& rgb) {
  impl_->ctx.makeCurrent();
  impl_->ctx.pollEvents();
  // Dragging with the left button turns the hull: a window's width is half a turn.
  GLFWwindow* w = impl_->ctx.window();
  double x = 0, y = 0;
  glfwGetCursorPos(w, &x, &y);
  int fw = 0, fh = 0;
  impl_->ctx.framebufferSize(&fw, &fh);
  if (glfwGetMouseButton(w, GLFW_MOUSE_BUTTON_LEFT) == GLFW_PRESS) {
    if (impl_->dragging && fw > 0) drag_rad_ -= (x - impl_->last_x) / fw * 3.14159265358979;
    impl_->dragging = true;
  } else {
    impl_->dragging = false;
  }
  impl_->last_x = x;
  glBindTexture(GL_TEXTURE_2D, impl_->tex);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB8, rgb.width, rgb.height, 0, GL_RGB, GL_UNSIGNED_BYTE, rgb.data.data());
  glBindFramebuffer(GL_READ_FRAMEBUFFER, impl_->fbo);
  glFramebufferTexture2D(GL_READ_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, impl_->tex, 0);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
  glClearColor(0, 0, 0, 1);
  glClear(GL_COLOR_BUFFER_BIT);
  // Image row 0 is the top: blit upside down, keeping the aspect.
  const double s = std::min(static_cast<double>(fw) / rgb.width, static_cast<double>(fh) / rgb.height);
  const int dw = static_cast<int>(rgb.width * s), dh = static_cast<int>(rgb.height * s);
  const int dx = (fw - dw) / 2, dy = (fh - dh) / 2;
  glBlitFramebuffer(0, 0, rgb.width, rgb.height, dx, dy + dh, dx + dw, dy, GL_COLOR_BUFFER_BIT, GL_LINEAR);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
  impl_->ctx.swapBuffers();
}

bool MonitorWindow::closed() const { return impl_->ctx.shouldClose(); }

}  // namespace mugen::capture::monitor
