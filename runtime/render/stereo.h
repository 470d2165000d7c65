// Off-axis (asymmetric) stereo for a fixed physical screen: a powerwall or CAVE wall given by
// three of its corners in the world, the eyes placed from a head pose and an eye separation.
// Each eye gets its own view and projection such that the screen rectangle is exactly the
// frustum's near-plane window seen from that eye (the generalized perspective projection).
#pragma once

#include <glm/glm.hpp>
#include <string>

namespace mugen::runtime {

enum class StereoMode { kMono, kSideBySide, kTopBottom, kAnaglyph, kQuadBuffer };
StereoMode parseStereoMode(const std::string& s);  // throws mugen::Error naming the mode
const char* stereoModeName(StereoMode m);

struct Screen {
  // World positions (metres) of the screen's lower-left, lower-right and upper-left corners.
  glm::dvec3 lower_left{-1.0, 2.0, 0.0};
  glm::dvec3 lower_right{1.0, 2.0, 0.0};
  glm::dvec3 upper_left{-1.0, 2.0, 2.25};

  double width() const { return glm::length(lower_right - lower_left); }
  double height() const { return glm::length(upper_left - lower_left); }
  glm::dvec3 right() const { return glm::normalize(lower_right - lower_left); }
  glm::dvec3 up() const { return glm::normalize(upper_left - lower_left); }
  glm::dvec3 normal() const { return glm::normalize(glm::cross(right(), up())); }  // toward viewer
  void validate(const std::string& where) const;  // corners distinct, edges perpendicular
};

struct HeadPose {
  glm::dvec3 position{0.0, -1.0, 1.6};  // between the eyes
  // The head's right direction (from left eye to right eye); zero: the screen's right.
  glm::dvec3 right{0.0, 0.0, 0.0};
};

struct EyeView {
  glm::dvec3 eye;
  glm::dmat4 view;        // camera (OpenGL: x right, y up, -z forward) from world
  glm::dmat4 projection;  // clip from camera
};

// Eye positions: head ± right * separation / 2. `which` is -1 (left), 0 (centre), +1 (right).
glm::dvec3 eyePosition(const HeadPose& head, const Screen& screen, double separation, int which);
EyeView offAxisView(const Screen& screen, const glm::dvec3& eye, double near_m, double far_m);

}  // namespace mugen::runtime
