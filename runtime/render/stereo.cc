#include "runtime/render/stereo.h"

#include <cmath>
#include <glm/gtc/matrix_transform.hpp>

#include "core/error.h"

namespace mugen::runtime {

StereoMode parseStereoMode(const std::string& s) {
  if (s == "mono") return StereoMode::kMono;
  if (s == "side-by-side") return StereoMode::kSideBySide;
  if (s == "top-bottom") return StereoMode::kTopBottom;
  if (s == "anaglyph") return StereoMode::kAnaglyph;
  if (s == "quad-buffer") return StereoMode::kQuadBuffer;
  throw Error("--stereo", "unsupported stereo mode '" + s +
                              "' (mono, side-by-side, top-bottom, anaglyph, quad-buffer)");
}

const char* stereoModeName(StereoMode m) {
  switch (m) {
    case StereoMode::kMono: return "mono";
    case StereoMode::kSideBySide: return "side-by-side";
    case StereoMode::kTopBottom: return "top-bottom";
    case StereoMode::kAnaglyph: return "anaglyph";
    case StereoMode::kQuadBuffer: return "quad-buffer";
  }
  return "?";
}

void Screen::validate(const std::string& where) const {
  for (const glm::dvec3* p : {&lower_left, &lower_right, &upper_left})
    for (int i = 0; i < 3; ++i)
      MUGEN_CHECK(std::isfinite((*p)[i]), where, "screen corner is not finite");
  MUGEN_CHECK(width() > 1e-6 && height() > 1e-6, where,
              "screen corners must be distinct (width " << width() << " m, height " << height()
                                                        << " m)");
  const double c = glm::dot(right(), up());
  MUGEN_CHECK(std::abs(c) < 1e-3, where,
              "screen edges are not perpendicular (cos " << c
                                                          << "): give lower-left, lower-right, "
                                                             "upper-left corners");
}

glm::dvec3 eyePosition(const HeadPose& head, const Screen& screen, double separation, int which) {
  glm::dvec3 right = head.right;
  if (glm::length(right) < 1e-9) right = screen.right();
  right = glm::normalize(right);
  return head.position + right * (0.5 * separation * which);
}

EyeView offAxisView(const Screen& screen, const glm::dvec3& eye, double n, double f) {
  const glm::dvec3 vr = screen.right(), vu = screen.up(), vn = screen.normal();
  const glm::dvec3 va = screen.lower_left - eye;
  const glm::dvec3 vb = screen.lower_right - eye;
  const glm::dvec3 vc = screen.upper_left - eye;
  const double d = -glm::dot(va, vn);  // eye to screen plane distance
  MUGEN_CHECK(d > 1e-6, "stereo", "the eye is behind or on the screen plane (distance " << d << " m)");
  const double l = glm::dot(vr, va) * n / d;
  const double r = glm::dot(vr, vb) * n / d;
  const double b = glm::dot(vu, va) * n / d;
  const double t = glm::dot(vu, vc) * n / d;
  EyeView v;
  v.eye = eye;
  v.projection = glm::frustum(l, r, b, t, n, f);
  // Rows vr, vu, vn: world directions into the screen-aligned frame, then the eye at the origin.
  glm::dmat4 rot(1.0);
  rot[0][0] = vr.x; rot[1][0] = vr.y; rot[2][0] = vr.z;
  rot[0][1] = vu.x; rot[1][1] = vu.y; rot[2][1] = vu.z;
  rot[0][2] = vn.x; rot[1][2] = vn.y; rot[2][2] = vn.z;
  v.view = rot * glm::translate(glm::dmat4(1.0), -eye);
  return v;
}

}  // namespace mugen::runtime
