#include "core/gl/context.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GLFW/glfw3.h>

#include <cstdlib>
#include <cstring>
#include <mutex>
#include <vector>

#include "core/error.h"
#include "core/gl/gl.h"

namespace mugen::gl {

namespace {

std::string glString(GLenum name) {
  const auto* s = reinterpret_cast<const char*>(glGetString(name));
  return s ? s : "";
}

const char* eglErrorName(EGLint e) {
  switch (e) {
    case EGL_SUCCESS: return "EGL_SUCCESS";
    case EGL_NOT_INITIALIZED: return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS: return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC: return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE: return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG: return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT: return "EGL_BAD_CONTEXT";
    case EGL_BAD_CURRENT_SURFACE: return "EGL_BAD_CURRENT_SURFACE";
    case EGL_BAD_DISPLAY: return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH: return "EGL_BAD_MATCH";
    case EGL_BAD_NATIVE_PIXMAP: return "EGL_BAD_NATIVE_PIXMAP";
    case EGL_BAD_NATIVE_WINDOW: return "EGL_BAD_NATIVE_WINDOW";
    case EGL_BAD_PARAMETER: return "EGL_BAD_PARAMETER";
    case EGL_BAD_SURFACE: return "EGL_BAD_SURFACE";
    case EGL_CONTEXT_LOST: return "EGL_CONTEXT_LOST";
    default: return "unknown EGL error";
  }
}

[[noreturn]] void eglFail(const std::string& step) {
  throw Error("EGL surfaceless context", step + " failed: " + eglErrorName(eglGetError()));
}

bool hasExtension(const char* list, const char* name) {
  if (!list) return false;
  const size_t n = std::strlen(name);
  for (const char* p = list; (p = std::strstr(p, name)) != nullptr; p += n) {
    if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
  }
  return false;
}

// Versions to try, newest first, down to the requested minimum.
std::vector<std::pair<int, int>> versionsDownTo(int min_major, int min_minor) {
  static const std::pair<int, int> kAll[] = {{4, 6}, {4, 5}, {4, 3}, {4, 1}, {3, 3}};
  std::vector<std::pair<int, int>> out;
  for (auto v : kAll)
    if (v.first > min_major || (v.first == min_major && v.second >= min_minor)) out.push_back(v);
  return out;
}

}  // namespace

void checkError(const std::string& where) {
  const GLenum e = glGetError();
  if (e == GL_NO_ERROR) return;
  const char* name = "unknown GL error";
  switch (e) {
    case GL_INVALID_ENUM: name = "GL_INVALID_ENUM"; break;
    case GL_INVALID_VALUE: name = "GL_INVALID_VALUE"; break;
    case GL_INVALID_OPERATION: name = "GL_INVALID_OPERATION"; break;
    case GL_INVALID_FRAMEBUFFER_OPERATION: name = "GL_INVALID_FRAMEBUFFER_OPERATION"; break;
    case GL_OUT_OF_MEMORY: name = "GL_OUT_OF_MEMORY"; break;
    default: break;
  }
  while (glGetError() != GL_NO_ERROR) {
  }
  throw Error(where, std::string("OpenGL reported ") + name);
}

ContextInfo Context::info() const {
  ContextInfo i;
  i.vendor = glString(GL_VENDOR);
  i.renderer = glString(GL_RENDERER);
  i.version = glString(GL_VERSION);
  i.glsl_version = glString(GL_SHADING_LANGUAGE_VERSION);
  glGetIntegerv(GL_MAJOR_VERSION, &i.major);
  glGetIntegerv(GL_MINOR_VERSION, &i.minor);
  return i;
}

// ---------------------------------------------------------------------------------------------

struct EglOffscreenContext::Impl {
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;
};

EglOffscreenContext::EglOffscreenContext(const OffscreenOptions& options)
    : impl_(std::make_unique<Impl>()) {
  const char* client_ext = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (!hasExtension(client_ext, "EGL_MESA_platform_surfaceless"))
    throw Error("EGL surfaceless context",
                "EGL_MESA_platform_surfaceless is not offered (is Mesa's libEGL installed?)");
  auto get_platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
      eglGetProcAddress("eglGetPlatformDisplayEXT"));
  if (!get_platform_display)
    throw Error("EGL surfaceless context", "eglGetPlatformDisplayEXT is not available");
  impl_->display = get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY,
                                        nullptr);
  if (impl_->display == EGL_NO_DISPLAY) eglFail("eglGetPlatformDisplayEXT(SURFACELESS_MESA)");
  EGLint egl_major = 0, egl_minor = 0;
  if (!eglInitialize(impl_->display, &egl_major, &egl_minor)) eglFail("eglInitialize");
  const char* disp_ext = eglQueryString(impl_->display, EGL_EXTENSIONS);
  if (!hasExtension(disp_ext, "EGL_KHR_surfaceless_context")) {
    eglTerminate(impl_->display);
    throw Error("EGL surfaceless context", "EGL_KHR_surfaceless_context is not offered");
  }
  if (!eglBindAPI(EGL_OPENGL_API)) eglFail("eglBindAPI(EGL_OPENGL_API)");

  const EGLint config_attribs[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
  EGLConfig config = nullptr;
  EGLint n_configs = 0;
  const bool no_config = hasExtension(disp_ext, "EGL_KHR_no_config_context");
  if (!no_config) {
    if (!eglChooseConfig(impl_->display, config_attribs, &config, 1, &n_configs) ||
        n_configs < 1)
      eglFail("eglChooseConfig(EGL_OPENGL_BIT)");
  }
  for (auto [major, minor] : versionsDownTo(options.min_major, options.min_minor)) {
    std::vector<EGLint> attribs = {EGL_CONTEXT_MAJOR_VERSION, major, EGL_CONTEXT_MINOR_VERSION,
                                   minor};
    if (major > 3 || (major == 3 && minor >= 2)) {
      attribs.push_back(EGL_CONTEXT_OPENGL_PROFILE_MASK);
      attribs.push_back(EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT);
    }
    if (options.debug) {
      attribs.push_back(EGL_CONTEXT_OPENGL_DEBUG);
      attribs.push_back(EGL_TRUE);
    }
    attribs.push_back(EGL_NONE);
    impl_->context = eglCreateContext(impl_->display, no_config ? EGL_NO_CONFIG_KHR : config,
                                      EGL_NO_CONTEXT, attribs.data());
    if (impl_->context != EGL_NO_CONTEXT) break;
  }
  if (impl_->context == EGL_NO_CONTEXT) {
    const EGLint err = eglGetError();
    eglTerminate(impl_->display);
    throw Error("EGL surfaceless context",
                "no OpenGL core context of version " + std::to_string(options.min_major) + "." +
                    std::to_string(options.min_minor) + " or newer: " + eglErrorName(err));
  }
  makeCurrent();
}

EglOffscreenContext::~EglOffscreenContext() {
  if (impl_->display == EGL_NO_DISPLAY) return;
  eglMakeCurrent(impl_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  if (impl_->context != EGL_NO_CONTEXT) eglDestroyContext(impl_->display, impl_->context);
  // The display is reference counted by nobody; terminating it would also kill other contexts
  // made on the same (shared) surfaceless display, so leave it to process exit.
}

void EglOffscreenContext::makeCurrent() {
  if (!eglMakeCurrent(impl_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, impl_->context))
    eglFail("eglMakeCurrent");
}

void EglOffscreenContext::releaseCurrent() {
  eglMakeCurrent(impl_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
}

// ---------------------------------------------------------------------------------------------

namespace {

std::mutex g_glfw_mutex;
int g_glfw_users = 0;
std::string g_glfw_last_error;

void glfwErrorCallback(int code, const char* description) {
  g_glfw_last_error = description ? description : ("GLFW error " + std::to_string(code));
}

}  // namespace

WindowContext::WindowContext(const WindowOptions& options) {
  std::lock_guard lock(g_glfw_mutex);
  const char* display = std::getenv("DISPLAY");
  const std::string where =
      std::string("GLFW window (DISPLAY=") + (display ? display : "unset") + ")";
  glfwSetErrorCallback(glfwErrorCallback);
  if (g_glfw_users == 0 && !glfwInit())
    throw Error(where, "glfwInit failed: " + g_glfw_last_error);
  ++g_glfw_users;
  glfwDefaultWindowHints();
  glfwWindowHint(GLFW_VISIBLE, options.visible ? GLFW_TRUE : GLFW_FALSE);
  glfwWindowHint(GLFW_SAMPLES, options.samples);
  glfwWindowHint(GLFW_CLIENT_API, GLFW_OPENGL_API);
  for (auto [major, minor] : versionsDownTo(options.min_major, options.min_minor)) {
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, major);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, minor);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
    window_ = glfwCreateWindow(options.width, options.height, options.title.c_str(), nullptr,
                               nullptr);
    if (window_) break;
  }
  if (!window_) {
    if (--g_glfw_users == 0) glfwTerminate();
    throw Error(where, "no window with an OpenGL " + std::to_string(options.min_major) + "." +
                           std::to_string(options.min_minor) +
                           " core context: " + g_glfw_last_error);
  }
  glfwMakeContextCurrent(window_);
  glfwSwapInterval(options.vsync ? 1 : 0);
}

WindowContext::~WindowContext() {
  std::lock_guard lock(g_glfw_mutex);
  if (window_) glfwDestroyWindow(window_);
  if (--g_glfw_users == 0) glfwTerminate();
}

void WindowContext::makeCurrent() { glfwMakeContextCurrent(window_); }
void WindowContext::releaseCurrent() { glfwMakeContextCurrent(nullptr); }
void WindowContext::swapBuffers() { glfwSwapBuffers(window_); }
void WindowContext::pollEvents() { glfwPollEvents(); }
bool WindowContext::shouldClose() const { return glfwWindowShouldClose(window_) != 0; }
void WindowContext::framebufferSize(int* width, int* height) const {
  glfwGetFramebufferSize(window_, width, height);
}

}  // namespace mugen::gl
