// Touch: surface distances, body-part names by geometry, hysteresis, and a headless run where a
// replayed stylus path touches the avatar's right hand at t = 2 s.
#include <gtest/gtest.h>

#include <fstream>

#include "runtime/input/replay.h"
#include "runtime/input/scripted_path.h"
#include "runtime/touch/body_parts.h"
#include "runtime/touch/interaction.h"
#include "runtime/touch/surface_query.h"
#include "runtime/touch/touch_detector.h"
#include "tests/runtime/touch/synthetic_avatar.h"
#include "tests/support/test_support.h"

namespace mugen::runtime::touch {
namespace {

TEST(TouchSurface, DistanceToABoxIsExact) {
  Mesh m;
  test::touch::addBox(m, {0, 0, 0}, {1, 1, 1});
  SurfaceQuery q(m);
  Eigen::Vector3d c;
  EXPECT_NEAR(q.distance({1.5, 0.5, 0.5}, &c), 0.5, 1e-12);
  EXPECT_NEAR((c - Eigen::Vector3d(1, 0.5, 0.5)).norm(), 0, 1e-12);
  EXPECT_NEAR(q.distance({0.5, 0.5, 0.9}), 0.1, 1e-12);  // inside: distance to the surface
  EXPECT_NEAR(q.distance({2, 2, 1}), std::sqrt(2.0), 1e-12);
  SurfaceQuery empty(Mesh{});
  EXPECT_TRUE(std::isinf(empty.distance({0, 0, 0})));
}

TEST(TouchBodyParts, UnlabelledSkeletonIsNamedByGeometry) {
  const ClipFrame f = test::touch::avatarFrame();
  const auto names = bodyPartNames(f.skeleton, Eigen::Vector3d(0, -1, 0));
  // avatarFrame lists the parts as: right leg, head, left arm, left leg, right arm.
  EXPECT_EQ(names, (std::vector<std::string>{"right_leg", "head", "left_arm", "left_leg", "right_arm"}));
  // Facing the other way swaps the sides.
  const auto back = bodyPartNames(f.skeleton, Eigen::Vector3d(0, 1, 0));
  EXPECT_EQ(back[4], "left_arm");
  EXPECT_EQ(back[0], "left_leg");
  // A label wins.
  Skeleton s = f.skeleton;
  s.parts[1].label = "crown";
  EXPECT_EQ(bodyPartNames(s, Eigen::Vector3d(0, -1, 0))[1], "crown");
  EXPECT_EQ(nearestPart(f.skeleton, {-0.8, 0, 1.35}), 4);
}

TEST(TouchDetector, HysteresisKeepsOneTouchAtTheBoundary) {
  input::TouchConfig tc;
  tc.radius_m = 0.05;
  tc.release_radius_m = 0.08;
  TouchDetector d(tc);
  auto frame = std::make_shared<ClipFrame>(test::touch::avatarFrame());
  const Eigen::Isometry3d id = Eigen::Isometry3d::Identity();
  int begins = 0, ends = 0;
  // Hover around 5-7 cm off the right hand: one touch, no chatter; then away: one release.
  for (double dx : {0.2, 0.06, 0.049, 0.055, 0.045, 0.07, 0.048, 0.075, 0.2}) {
    if (auto e = d.update({test::touch::kRightHandX - dx, 0, 1.35}, frame, id)) {
      (e->kind == TouchEvent::Kind::kBegin ? begins : ends)++;
      if (e->kind == TouchEvent::Kind::kBegin) {
        EXPECT_EQ(e->part, "right_arm");
      }
    }
  }
  EXPECT_EQ(begins, 1);
  EXPECT_EQ(ends, 1);
  EXPECT_EQ(d.surfaceBuilds(), 1u);
}

// Headless playback of the avatar graph written into `dir`, one display frame per content frame.
PlaybackOptions avatarPlayback(const test::TempDir& dir) {
  test::touch::writeAvatarGraph(dir.str());
  PlaybackOptions po;
  po.graph_dir = dir.str();
  po.render = false;
  po.config.display_hz = 30;
  return po;
}

TEST(TouchHeadless, ReplayedStylusTouchesTheRightHandAndTheRuleServesIt) {
  test::TempDir dir;
  PlaybackOptions po = avatarPlayback(dir);
  po.mode = "interactive";
  po.config.start_clip = "idle";
  po.event_log_path = dir.str("events.jsonl");

  input::InteractionConfig ic;
  ic.input.device = input::DeviceKind::kHydra;
  ic.input.world_from_device.translation() = Eigen::Vector3d(0, -1.5, 1.0);
  ic.input.tip_offset = Eigen::Vector3d(0, 0.12, 0);
  ic.touch.rules = {{"right_arm", "wave"}, {"any", "idle"}};
  // Far away, then in to 2 cm off the right hand, arriving within 5 cm at t ~= 2 s.
  const double hx = test::touch::kRightHandX;
  const std::vector<input::PathKey> keys = {{0.0, {hx - 0.4, -0.4, 1.35}},
                                            {1.9, {hx - 0.11, 0, 1.35}},
                                            {2.0, {hx - 0.03, 0, 1.35}},
                                            {3.0, {hx - 0.03, 0, 1.35}}};
  writeRecording(dir.str("stylus.jsonl"), input::hydraPath(keys, ic.input));

  Playback p(po);
  Interaction touch(ic, std::make_unique<input::ReplaySource>(input::readRecording(dir.str("stylus.jsonl"))));
  ContentFrame shown_at_touch;
  bool seen = false;
  DisplayFrame last;
  for (int i = 0; i < 150; ++i) {
    touch.update(p, i / po.config.display_hz);
    if (!seen && !touch.touches().empty()) {
      seen = true;
      shown_at_touch = last.shown;
    }
    last = p.step();
    touch.afterStep(last);
  }
  ASSERT_EQ(touch.touches().size(), 1u);
  const TouchRecord& r = touch.touches()[0];
  EXPECT_EQ(r.part, "right_arm");
  EXPECT_EQ(r.clip, "wave");
  EXPECT_NEAR(r.t_s, 2.0, 0.1);
  ASSERT_GE(shown_at_touch.clip, 0);
  const int wave = p.graph().clipIndex("wave");
  const int32_t shortest = p.player().paths().wait[shown_at_touch.clip][shown_at_touch.frame][wave];
  ASSERT_GT(shortest, 0);
  ASSERT_GE(r.frames_to_motion, 0) << "the motion never started";
  EXPECT_LE(r.frames_to_motion, shortest + 1);
  std::printf("touch at t = %.3f s on frame %u of idle: wave after %lld frames (shortest wait %d)\n", r.t_s,
              shown_at_touch.frame, static_cast<long long>(r.frames_to_motion), shortest);
  EXPECT_EQ(touch.report()["reports_rejected"], 0);

  // The event log names the touch.
  std::ifstream log(dir.str("events.jsonl"));
  std::string line;
  bool logged = false;
  while (std::getline(log, line)) {
    const auto j = nlohmann::json::parse(line);
    if (j["event"] == "touch") logged = j["part"] == "right_arm" && j["clip"] == "wave";
  }
  EXPECT_TRUE(logged);
}

TEST(TouchHeadless, GarbageAndAFinishedDeviceDoNotStopPlayback) {
  test::TempDir dir;
  const PlaybackOptions po = avatarPlayback(dir);
  input::Recording rec;
  rec.device = input::DeviceKind::kHydra;
  for (int i = 0; i < 30; ++i) rec.reports.push_back({i * 0.01, std::vector<uint8_t>(i, 0xab)});
  Playback p(po);
  Interaction touch({}, std::make_unique<input::ReplaySource>(rec));
  for (int i = 0; i < 60; ++i) {
    touch.update(p, i / 30.0);
    touch.afterStep(p.step());
  }
  EXPECT_EQ(touch.report()["reports_rejected"], 30);
  EXPECT_EQ(touch.report()["status"], "finished");
  EXPECT_TRUE(touch.touches().empty());
}

}  // namespace
}  // namespace mugen::runtime::touch
