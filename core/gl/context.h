// OpenGL contexts: an EGL surfaceless one for headless rendering into framebuffer objects (the
// virtual studio, offscreen runtime renders, tests) and a GLFW window for the interactive
// runtime. Both give an OpenGL core profile of at least 4.1 (4.5 on Mesa llvmpipe).
#pragma once

#include <memory>
#include <string>

struct GLFWwindow;

namespace mugen::gl {

struct ContextInfo {
  std::string vendor, renderer, version, glsl_version;
  int major = 0, minor = 0;
};

class Context {
 public:
  Context() = default;
  virtual ~Context() = default;
  // A context owns its window or display connection: neither it nor its subclasses copy.
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;
  // GL calls go to the context current on the calling thread.
  virtual void makeCurrent() = 0;
  virtual void releaseCurrent() = 0;
  ContextInfo info() const;  // needs the context current
};

struct OffscreenOptions {
  int min_major = 4, min_minor = 1;  // the oldest version accepted
  bool debug = false;
};

// EGL_PLATFORM_SURFACELESS_MESA: no X server, no window, no pbuffer; render into FBOs.
// Tries 4.6, 4.5, ... down to the minimum; throws mugen::Error saying which EGL step failed.
class EglOffscreenContext final : public Context {
 public:
  explicit EglOffscreenContext(const OffscreenOptions& options = {});
  ~EglOffscreenContext() override;

  void makeCurrent() override;
  void releaseCurrent() override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct WindowOptions {
  int width = 1280, height = 720;
  std::string title = "mugen";
  bool visible = true;
  bool vsync = true;
  int min_major = 4, min_minor = 1;
  int samples = 0;  // MSAA samples of the default framebuffer
};

// A GLFW window with its own context. Needs an X server (or Xvfb); without one the constructor
// throws mugen::Error naming the DISPLAY it tried.
class WindowContext final : public Context {
 public:
  explicit WindowContext(const WindowOptions& options = {});
  ~WindowContext() override;

  void makeCurrent() override;
  void releaseCurrent() override;
  void swapBuffers();
  void pollEvents();
  bool shouldClose() const;
  void framebufferSize(int* width, int* height) const;
  GLFWwindow* window() const { return window_; }

 private:
  GLFWwindow* window_ = nullptr;
};

}  // namespace mugen::gl
