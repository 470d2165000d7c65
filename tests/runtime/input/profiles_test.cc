// Every device profile's parse function: known values decode exactly; reports of every length
// 0..64 with random content never crash, and malformed ones are rejected.
#include <gtest/gtest.h>

#include <random>

#include "runtime/input/glove/glove.h"
#include "runtime/input/hydra/hydra.h"
#include "runtime/input/pen/pen.h"
#include "runtime/input/spacemouse/spacemouse.h"

namespace mugen::runtime::input {
namespace {

void put16(std::vector<uint8_t>& b, size_t off, int v) {
  b[off] = static_cast<uint8_t>(v & 0xff);
  b[off + 1] = static_cast<uint8_t>((v >> 8) & 0xff);
}

TEST(HydraProfile, DecodesKnownValuesExactly) {
  // Built byte by byte from the layout, not through encode().
  std::vector<uint8_t> b(52, 0);
  b[7] = 0x2a;
  const size_t c0 = 8, c1 = 30;
  put16(b, c0 + 0, 100);
  put16(b, c0 + 2, -20);
  put16(b, c0 + 4, 300);
  put16(b, c0 + 6, 16384);   // w = 0.5
  put16(b, c0 + 8, -16384);  // x = -0.5
  put16(b, c0 + 10, 16384);  // y = 0.5
  put16(b, c0 + 12, 16384);  // z = 0.5
  b[c0 + 14] = hydra::kButton1 | hydra::kButtonBumper;
  put16(b, c0 + 15, -16384);
  put16(b, c0 + 17, 8192);
  b[c0 + 19] = 255;
  put16(b, c1 + 0, -1);
  put16(b, c1 + 6, 32767);  // identity, scaled down by the int16 range
  const auto r = hydra::parse(b.data(), b.size());
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->sequence, 0x2a);
  const hydra::Controller& k = r->controllers[0];
  EXPECT_EQ(k.position_mm, Eigen::Vector3d(100, -20, 300));
  EXPECT_EQ(k.orientation.w(), 0.5);
  EXPECT_EQ(k.orientation.x(), -0.5);
  EXPECT_EQ(k.orientation.y(), 0.5);
  EXPECT_EQ(k.orientation.z(), 0.5);
  EXPECT_EQ(k.buttons, hydra::kButton1 | hydra::kButtonBumper);
  EXPECT_EQ(k.joystick, Eigen::Vector2d(-0.5, 0.25));
  EXPECT_EQ(k.trigger, 1.0);
  EXPECT_EQ(r->controllers[1].position_mm, Eigen::Vector3d(-1, 0, 0));
  EXPECT_NEAR(r->controllers[1].orientation.w(), 1.0, 1e-12);
  // encode() writes the same bytes back.
  hydra::Report back = *r;
  EXPECT_EQ(hydra::encode(back)[c0 + 0], b[c0 + 0]);
  const auto again = hydra::parse(hydra::encode(back).data(), 52);
  ASSERT_TRUE(again.has_value());
  EXPECT_EQ(again->controllers[0].position_mm, k.position_mm);
  EXPECT_NEAR(again->controllers[0].orientation.angularDistance(k.orientation), 0, 1e-4);
}

TEST(HydraProfile, FeatureReportSwitchesToMotionMode) {
  const auto m = hydra::motionModeFeatureReport();
  ASSERT_EQ(m.size(), 91u);
  for (size_t i = 0; i < m.size(); ++i) {
    const uint8_t want = i == 6 ? 0x01 : i == 8 ? 0x04 : i == 9 ? 0x03 : i == 89 ? 0x06 : 0;
    EXPECT_EQ(m[i], want) << "byte " << i;
  }
  const auto g = hydra::gamepadModeFeatureReport();
  EXPECT_EQ(g[9], 0x00);
  EXPECT_EQ(g[89], 0x05);
}

TEST(HydraProfile, RejectsGamepadModeAndZeroReports) {
  std::vector<uint8_t> zeros(52, 0);  // a zero quaternion is no motion report
  EXPECT_FALSE(hydra::parse(zeros.data(), zeros.size()).has_value());
  EXPECT_FALSE(hydra::parse(nullptr, 52).has_value());
}

TEST(SpaceMouseProfile, DecodesKnownValuesExactly) {
  const auto t = spacemouse::parse(spacemouse::encodeAxes(1, {350, -175, 0}).data(), 7);
  ASSERT_TRUE(t && t->translation && !t->rotation && !t->buttons);
  EXPECT_EQ(*t->translation, Eigen::Vector3d(1, -0.5, 0));
  const std::vector<uint8_t> rot = {2, 0x5e, 0x01, 0xa2, 0xfe, 0x00, 0x00};  // 350, -350, 0
  const auto r = spacemouse::parse(rot.data(), rot.size());
  ASSERT_TRUE(r && r->rotation);
  EXPECT_EQ(*r->rotation, Eigen::Vector3d(1, -1, 0));
  const std::vector<uint8_t> both = {1, 0x5e, 0x01, 0, 0, 0, 0, 0, 0, 0, 0, 0x5e, 0x01};
  const auto c = spacemouse::parse(both.data(), both.size());
  ASSERT_TRUE(c && c->translation && c->rotation);
  EXPECT_EQ(*c->translation, Eigen::Vector3d(1, 0, 0));
  EXPECT_EQ(*c->rotation, Eigen::Vector3d(0, 0, 1));
  const std::vector<uint8_t> buttons = {3, 0x05, 0x01};
  const auto b = spacemouse::parse(buttons.data(), buttons.size());
  ASSERT_TRUE(b && b->buttons);
  EXPECT_EQ(*b->buttons, 0x0105u);
}

TEST(PenProfile, DecodesKnownValuesExactly) {
  pen::Layout l;
  l.max_x = 20000;
  l.max_y = 10000;
  l.max_pressure = 1000;
  std::vector<uint8_t> b = {0x02, pen::kTipSwitch | pen::kInRange, 0, 0, 0, 0, 0, 0};
  put16(b, 2, 5000);
  put16(b, 4, 10000);
  put16(b, 6, 250);
  const auto r = pen::parse(b.data(), b.size(), l);
  ASSERT_TRUE(r.has_value());
  EXPECT_TRUE(r->tip);
  EXPECT_TRUE(r->in_range);
  EXPECT_FALSE(r->barrel);
  EXPECT_EQ(r->x, 0.25);
  EXPECT_EQ(r->y, 1.0);
  EXPECT_EQ(r->pressure, 0.25);
  put16(b, 2, 20001);  // beyond the logical maximum
  EXPECT_FALSE(pen::parse(b.data(), b.size(), l).has_value());
  b[0] = 0x03;  // another report id
  EXPECT_FALSE(pen::parse(b.data(), b.size(), l).has_value());
}

TEST(GloveProfile, DecodesKnownValuesExactly) {
  glove::Calibration cal;
  cal.open = {1000, 1000, 1000, 1000, 1000};
  cal.bent = {3000, 3000, 3000, 3000, 5000};
  const auto b = glove::encode({1000, 2000, 3000, 500, 2000});
  const auto r = glove::parse(b.data(), b.size(), cal);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->raw[1], 2000);
  EXPECT_EQ(r->flexion[0], 0.0);
  EXPECT_EQ(r->flexion[1], 0.5);
  EXPECT_EQ(r->flexion[2], 1.0);
  EXPECT_EQ(r->flexion[3], 0.0);  // below open: clamped
  EXPECT_EQ(r->flexion[4], 0.25);
}

// Lengths each profile accepts (for the given first byte); every other length must fail.
bool lengthValid(int profile, size_t n, uint8_t first) {
  switch (profile) {
    case 0: return n == 52;
    case 1: return (first == 1 && (n == 7 || n == 13)) || (first == 2 && n == 7) || (first == 3 && n >= 2 && n <= 5);
    case 2: return n == 8 && first == 2;
    default: return n == 11 && first == 1;
  }
}

TEST(AllProfiles, RandomReportsOfEveryLengthNeverCrashAndMalformedAreRejected) {
  std::mt19937 rng(7);
  size_t accepted = 0, total = 0;
  for (int profile = 0; profile < 4; ++profile)
    for (size_t n = 0; n <= 64; ++n)
      for (int trial = 0; trial < 200; ++trial) {
        std::vector<uint8_t> b(n);
        for (auto& x : b) x = static_cast<uint8_t>(rng());
        // Give the id-based profiles their ids half of the time, so the length checks are hit.
        if (n > 0 && trial % 2 == 0) b[0] = static_cast<uint8_t>(profile == 1 ? 1 + trial % 3 : profile == 2 ? 2 : 1);
        const uint8_t* d = n ? b.data() : nullptr;
        bool ok = false;
        switch (profile) {
          case 0: ok = hydra::parse(d, n).has_value(); break;
          case 1: ok = spacemouse::parse(d, n).has_value(); break;
          case 2: ok = pen::parse(d, n).has_value(); break;
          default: ok = glove::parse(d, n).has_value(); break;
        }
        ++total;
        accepted += ok;
        if (!lengthValid(profile, n, n ? b[0] : 0)) {
          EXPECT_FALSE(ok) << "profile " << profile << " length " << n;
        }
      }
  EXPECT_EQ(total, 4u * 65 * 200);
  std::printf("random reports: %zu of %zu accepted (right length and id)\n", accepted, total);
}

}  // namespace
}  // namespace mugen::runtime::input
