#include "runtime/render/stereo.h"

#include <gtest/gtest.h>

#include "core/error.h"

namespace mugen::runtime {
namespace {

glm::dvec2 toScreenMetres(const EyeView& v, const Screen& s, const glm::dvec3& p) {
  const glm::dvec4 clip = v.projection * v.view * glm::dvec4(p, 1.0);
  const glm::dvec3 ndc = glm::dvec3(clip) / clip.w;
  return {(ndc.x + 1) / 2 * s.width(), (ndc.y + 1) / 2 * s.height()};
}

TEST(Stereo, ScreenCornersMapToTheViewportCorners) {
  Screen s;
  const glm::dvec3 eye(0.3, -0.5, 1.7);  // off centre: the frustum must be asymmetric
  const EyeView v = offAxisView(s, eye, 0.05, 50);
  const glm::dvec2 ll = toScreenMetres(v, s, s.lower_left);
  const glm::dvec2 ur = toScreenMetres(v, s, s.lower_right + (s.upper_left - s.lower_left));
  EXPECT_NEAR(ll.x, 0, 1e-9);
  EXPECT_NEAR(ll.y, 0, 1e-9);
  EXPECT_NEAR(ur.x, s.width(), 1e-9);
  EXPECT_NEAR(ur.y, s.height(), 1e-9);
}

TEST(Stereo, ParallaxMatchesSimilarTriangles) {
  Screen s;  // the screen plane is y = 2, viewer at y = -1: 3 m away
  HeadPose head;
  head.position = {0, -1, 1.2};
  const double sep = 0.064;
  const EyeView l = offAxisView(s, eyePosition(head, s, sep, -1), 0.05, 50);
  const EyeView r = offAxisView(s, eyePosition(head, s, sep, +1), 0.05, 50);
  for (double depth : {1.5, 3.0, 6.0}) {  // in front of, on and behind the screen
    const glm::dvec3 p(0, -1 + depth, 1.2);
    const double parallax = toScreenMetres(r, s, p).x - toScreenMetres(l, s, p).x;
    EXPECT_NEAR(parallax, sep * (depth - 3.0) / depth, 1e-9) << "depth " << depth;
  }
}

TEST(Stereo, BadModesAndScreensAreClearErrors) {
  EXPECT_THROW(parseStereoMode("holographic"), Error);
  EXPECT_EQ(parseStereoMode("anaglyph"), StereoMode::kAnaglyph);
  Screen bad;
  bad.upper_left = bad.lower_right + glm::dvec3(0, 0, 1);  // skewed
  EXPECT_THROW(bad.validate("runtime.json: screen"), Error);
  Screen s;
  EXPECT_THROW(offAxisView(s, glm::dvec3(0, 3, 1), 0.05, 50), Error);  // behind the screen
}

}  // namespace
}  // namespace mugen::runtime
