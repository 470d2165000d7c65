// The GLFW window context; needs an X server (make test runs under xvfb-run when DISPLAY is
// unset), and skips with a message otherwise.
#include <gtest/gtest.h>

#include <cstdlib>

#include "core/error.h"
#include "core/gl/context.h"
#include "core/gl/gl.h"

namespace mugen::gl {
namespace {

TEST(GlWindow, ClearsAndReadsBackTheDefaultFramebuffer) {
  if (!std::getenv("DISPLAY")) GTEST_SKIP() << "no DISPLAY: run under xvfb-run -a to test windows";
  WindowContext win({.width = 160, .height = 120, .title = "mugen test", .visible = false,
                     .vsync = false});
  const ContextInfo info = win.info();
  EXPECT_GE(info.major * 10 + info.minor, 41) << info.version;
  int w = 0, h = 0;
  win.framebufferSize(&w, &h);
  ASSERT_EQ(w, 160);
  ASSERT_EQ(h, 120);
  glViewport(0, 0, w, h);
  glClearColor(1.0f, 0.5f, 0.0f, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT);
  glFinish();
  std::vector<uint8_t> pixels(4 * w * h);
  glReadBuffer(GL_BACK);
  glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, pixels.data());
  checkError("window readback");
  EXPECT_EQ(pixels[0], 255);
  EXPECT_NEAR(pixels[1], 128, 1);
  EXPECT_EQ(pixels[2], 0);
  win.swapBuffers();
  win.pollEvents();
  EXPECT_FALSE(win.shouldClose());
}

TEST(GlWindow, NoDisplayIsAClearError) {
  const char* old = std::getenv("DISPLAY");
  const std::string saved = old ? old : "";
  ::setenv("DISPLAY", ":987", 1);  // no server there
  try {
    WindowContext win({.visible = false});
    ADD_FAILURE() << "opened a window on a display that does not exist";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("DISPLAY=:987"), std::string::npos) << e.what();
  }
  if (old) ::setenv("DISPLAY", saved.c_str(), 1);
  else ::unsetenv("DISPLAY");
}

}  // namespace
}  // namespace mugen::gl
