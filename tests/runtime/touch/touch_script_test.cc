// A scripted visitor: the stylus path built for "right arm, then head" touches exactly those
// parts when replayed, and each touch switches the motion by its rule.
#include "runtime/touch/touch_script.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "runtime/input/scripted_path.h"
#include "tests/runtime/touch/synthetic_avatar.h"
#include "tests/support/test_support.h"

namespace mugen::runtime::touch {
namespace {

struct Scene {
  PlaybackOptions po;
  input::InteractionConfig ic;
};

Scene avatarSetup(const std::string& dir) {
  test::touch::writeAvatarGraph(dir);
  Scene s;
  s.po.graph_dir = dir;
  s.po.mode = "interactive";
  s.po.config.display_hz = 60;
  s.po.config.start_clip = "idle";
  s.ic.input.world_from_device.translation() = Eigen::Vector3d(0, -1.5, 1.0);
  s.ic.input.tip_offset = Eigen::Vector3d(0, 0.12, 0);
  s.ic.touch.rules = {{"right_arm", "wave"}, {"head", "idle"}};
  return s;
}

TEST(TouchScript, TouchesTheRightArmThenTheHeadAndSwitchesByTheRules) {
  test::TempDir dir;
  const Scene s = avatarSetup(dir.str());
  const TouchScript script = scriptTouches(s.po, s.ic, {{"right_arm", 1.5}, {"head", 4.0}});
  ASSERT_EQ(script.touches.size(), 2u);
  EXPECT_EQ(script.touches[0].part, "right_arm");
  EXPECT_EQ(script.touches[0].clip, "wave");
  EXPECT_EQ(script.touches[1].part, "head");
  EXPECT_EQ(script.touches[1].clip, "idle");
  // Contact comes a little before the tip reaches the part's end, inside the surface.
  EXPECT_NEAR(script.touches[0].t_s, 1.5, 0.4);
  EXPECT_NEAR(script.touches[1].t_s, 4.0, 0.4);
  // Real Hydra reports at the device's rate, written and read back bit for bit.
  EXPECT_GT(script.recording.reports.size(), 4.0 * input::kHydraReportHz);
  for (const auto& r : script.recording.reports) ASSERT_EQ(r.bytes.size(), 52u);
  input::writeRecording(dir.str("stylus.jsonl"), script.recording);
  EXPECT_EQ(input::readRecording(dir.str("stylus.jsonl")).reports.size(), script.recording.reports.size());
}

TEST(TouchScript, UnknownPartsAndBadTimesAreErrors) {
  test::TempDir dir;
  const Scene s = avatarSetup(dir.str());
  EXPECT_THROW(scriptTouches(s.po, s.ic, {{"tail", 2.0}}), Error);
  EXPECT_THROW(scriptTouches(s.po, s.ic, {{"head", 0.1}}), Error);
  EXPECT_THROW(scriptTouches(s.po, s.ic, {{"head", 3.0}, {"right_arm", 2.0}}), Error);
}

}  // namespace
}  // namespace mugen::runtime::touch
