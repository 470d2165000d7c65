// The one place that pulls in the OpenGL API. Include it only from .cc files that issue GL calls:
// the public headers of core/gl/ speak in plain integers so that their users stay GL-free.
// No loader (glad, GLEW): libglvnd's libOpenGL exports every core entry point up to 4.6 and
// dispatches to whichever context (EGL or GLX) is current.
#pragma once

#ifndef GL_GLEXT_PROTOTYPES
#define GL_GLEXT_PROTOTYPES 1
#endif
#include <GL/glcorearb.h>

#include <string>

namespace mugen::gl {

// Throws mugen::Error(where, "<GL error name>") when glGetError() reports anything.
void checkError(const std::string& where);

}  // namespace mugen::gl
