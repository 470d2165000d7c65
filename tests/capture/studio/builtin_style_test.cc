// The seeded cast of the built-in actor: seed 0 is the demo actor, a seed always gives the same
// performer, the seeds 1-20 documented in docs/actors.md vary in the ways promised (height, skin
// tones across the Monk scale, every hair style, every kind of clothes, accessories), every
// performer is one closed piece whose bones lie inside it, and bad specs name their field.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

#include "capture/studio/actor.h"
#include "capture/studio/builtin_body.h"
#include "capture/studio/builtin_style.h"
#include "core/error.h"
#include "tests/support/test_support.h"

namespace mugen::studio {
namespace {

using builtin::Style;

constexpr int kCast = 20;  // the seeds docs/actors.md shows

// WCAG relative luminance of an sRGB colour, 0 (black) to 1 (white).
double luminance(const Rgb& c) {
  double y = 0;
  const double w[3] = {0.2126, 0.7152, 0.0722};
  for (int i = 0; i < 3; ++i) {
    const double v = c[i] / 255.0;
    y += w[i] * (v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4));
  }
  return y;
}

// Winding number of a closed (possibly self-overlapping) surface about p: the signed crossings
// of a ray along +X (triangles facing +X count +1), positive inside.
int winding(const Mesh& m, const Eigen::Vector3d& p) {
  int w = 0;
  for (const Triangle& t : m.triangles) {
    const Eigen::Vector3d a = m.positions[t[0]].cast<double>() - p, b = m.positions[t[1]].cast<double>() - p,
                          c = m.positions[t[2]].cast<double>() - p;
    // The ray is the +X half-line through the origin: project onto the YZ plane.
    const double d = (b.y() - a.y()) * (c.z() - a.z()) - (c.y() - a.y()) * (b.z() - a.z());
    if (std::abs(d) < 1e-18) continue;
    const double u = (-a.y() * (c.z() - a.z()) + (c.y() - a.y()) * a.z()) / d;
    const double v = ((b.y() - a.y()) * -a.z() + a.y() * (b.z() - a.z())) / d;
    if (u < 0 || v < 0 || u + v > 1) continue;
    if (a.x() + u * (b.x() - a.x()) + v * (c.x() - a.x()) <= 0) continue;
    w += d > 0 ? 1 : -1;
  }
  return w;
}

TEST(BuiltinCast, SeedZeroIsTheDemoActor) {
  EXPECT_EQ(builtin::styleJson(builtin::styleFromSeed(0)), builtin::styleJson(Style{}));
  EXPECT_EQ(builtin::styleJson(builtin::parseStyle("builtin:seed=0")), builtin::styleJson(Style{}));
  const auto demo = loadActor("builtin", {});
  const auto zero = loadActor("builtin:seed=0", {});
  for (const char* motion : {"idle", "jump"}) {
    const PosedActor a = demo->pose(motion, 0.7), b = zero->pose(motion, 0.7);
    ASSERT_EQ(a.mesh.positions.size(), b.mesh.positions.size());
    for (size_t v = 0; v < a.mesh.positions.size(); ++v) ASSERT_EQ(a.mesh.positions[v], b.mesh.positions[v]);
    EXPECT_EQ(a.mesh.colors, b.mesh.colors);
    EXPECT_EQ(a.joint_positions, b.joint_positions);
  }
}

TEST(BuiltinCast, TheSameSeedGivesTheSameActor) {
  EXPECT_EQ(builtin::styleJson(builtin::styleFromSeed(7)), builtin::styleJson(builtin::styleFromSeed(7)));
  // A costume that spells out seed 7's every field is seed 7.
  test::TempDir dir;
  const std::string costume = dir.str("seed7.json");
  nlohmann::json keys = builtin::styleJson(builtin::styleFromSeed(7));
  keys.erase("seed");
  std::ofstream(costume) << keys.dump(2);
  EXPECT_EQ(builtin::styleJson(builtin::parseStyle("builtin:costume=" + costume)).dump(),
            [&] { auto j = builtin::styleJson(builtin::styleFromSeed(7)); j["seed"] = 0; return j.dump(); }());
  const auto a = loadActor("builtin:seed=7", {}), b = loadActor("builtin:seed=7", {});
  const PosedActor pa = a->pose("wave", 1.1), pb = b->pose("wave", 1.1);
  EXPECT_EQ(pa.mesh.positions, pb.mesh.positions);
  EXPECT_EQ(pa.mesh.colors, pb.mesh.colors);
  EXPECT_EQ(pa.joint_positions, pb.joint_positions);
}

TEST(BuiltinCast, TheCastVariesAsDocumented) {
  std::set<int> hair, clothes, accessories;
  std::set<std::string> styles;
  double shortest = 1e9, tallest = 0;
  for (int seed = 1; seed <= kCast; ++seed) {
    const Style s = builtin::styleFromSeed(seed);
    hair.insert(static_cast<int>(s.hair));
    clothes.insert(static_cast<int>(s.clothes));
    accessories.insert(static_cast<int>(s.accessory));
    styles.insert(builtin::styleJson(s).dump());
    const auto actor = loadActor("builtin:seed=" + std::to_string(seed), {});
    const double h = actor->pose("idle", 0).mesh.bounds().sizes().z();
    shortest = std::min(shortest, h);
    tallest = std::max(tallest, h);
  }
  RecordProperty("shortest_m", std::to_string(shortest));
  RecordProperty("tallest_m", std::to_string(tallest));
  EXPECT_EQ(styles.size(), static_cast<size_t>(kCast));
  EXPECT_EQ(hair.size(), 4u) << "short, long, ponytail, buns";
  EXPECT_EQ(clothes.size(), 4u) << "tight, loose, skirt, coat";
  EXPECT_EQ(accessories.size(), 3u) << "none, hat, bag";
  EXPECT_LT(shortest, 1.68);
  EXPECT_GT(tallest, 1.82);
}

// Seeds 1-10 walk the Monk scale from its lightest swatch to its darkest, and so do 11-20:
// seed N's skin lies between swatch N-1 mod 10 and the next, channel by channel.
TEST(BuiltinCast, SkinTonesCoverTheWholeRange) {
  const auto& monk = builtin::monkSkinTones();
  for (int seed = 1; seed <= kCast; ++seed) {
    const Rgb skin = builtin::styleFromSeed(seed).color(builtin::Region::kSkin);
    const int tone = (seed - 1) % 10;
    const Rgb a = monk[tone], b = monk[std::min(tone + 1, 9)];
    for (int c = 0; c < 3; ++c) {
      EXPECT_GE(skin[c], std::min(a[c], b[c])) << "seed " << seed;
      EXPECT_LE(skin[c], std::max(a[c], b[c])) << "seed " << seed;
    }
  }
  EXPECT_GT(luminance(builtin::styleFromSeed(1).color(builtin::Region::kSkin)), 0.75);
  EXPECT_LT(luminance(builtin::styleFromSeed(10).color(builtin::Region::kSkin)), 0.03);
  // The skin colour is on the performer: the hands wear it.
  const PosedActor p = loadActor("builtin:seed=10", {})->pose("idle", 0);
  const Eigen::Vector3f hand = p.joint_positions[builtin::kLHandEnd].cast<float>();
  size_t nearest = 0;
  for (size_t v = 0; v < p.mesh.positions.size(); ++v)
    if ((p.mesh.positions[v] - hand).norm() < (p.mesh.positions[nearest] - hand).norm()) nearest = v;
  EXPECT_EQ(p.mesh.colors[nearest], builtin::styleFromSeed(10).color(builtin::Region::kSkin));
}

// Every performer of the cast (and the demo actor, seed 0) is one closed piece, and in every
// motion the points along the bones of its skeleton (the ground-truth joints) lie inside its
// surface. Linear blend skinning creases a little where a skirt, a coat or a backpack meets a
// swinging limb: up to 6 of a performer's 525 bone points (1.1 %) fall just outside there; the
// demo actor has none outside.
TEST(BuiltinCast, EveryPerformerIsOneClosedPieceWithItsBonesInside) {
  int all_outside = 0;
  for (int seed = 0; seed <= kCast; ++seed) {
    const auto actor = loadActor("builtin:seed=" + std::to_string(seed), {});
    int outside = 0, points = 0;
    std::string where;
    for (const auto& m : actor->motions()) {
      const PosedActor p = actor->pose(m.name, 0.37 * m.duration_s);
      ASSERT_TRUE(p.mesh.isClosed()) << "seed " << seed << " " << m.name;
      ASSERT_EQ(p.mesh.connectedComponents(), 1) << "seed " << seed << " " << m.name;
      for (size_t j = 1; j < p.joints.size(); ++j) {
        const Eigen::Vector3d a = p.joint_positions[p.joints[j].parent], b = p.joint_positions[j];
        for (double t : {0.1, 0.3, 0.5, 0.7, 0.9}) {
          ++points;
          if (winding(p.mesh, a + t * (b - a)) <= 0) {
            ++outside;
            where += " " + m.name + ":" + p.joints[j].name;
          }
        }
      }
    }
    all_outside += outside;
    if (seed == 0) {
      EXPECT_EQ(outside, 0) << "the demo actor:" << where;
    }
    EXPECT_LE(outside, 0.015 * points) << "seed " << seed << ": " << outside << " of " << points
                                       << " bone points outside the surface:" << where;
  }
  RecordProperty("bone_points_outside", std::to_string(all_outside));
}

TEST(BuiltinCast, KeysOverrideTheSeed) {
  const Style s = builtin::parseStyle("builtin:hair=buns,seed=3,buns=1,clothes=skirt,color.shirt=#102030,height=1.1");
  EXPECT_EQ(s.seed, 3u);
  EXPECT_EQ(s.hair, builtin::Hair::kBuns);
  EXPECT_EQ(s.buns, 1);
  EXPECT_EQ(s.clothes, builtin::Clothes::kSkirt);
  EXPECT_EQ(s.color(builtin::Region::kShirt), (Rgb{0x10, 0x20, 0x30}));
  EXPECT_EQ(s.body.height, 1.1);
  EXPECT_EQ(s.color(builtin::Region::kSkin), builtin::styleFromSeed(3).color(builtin::Region::kSkin));
}

TEST(BuiltinCast, BadSpecsNameTheirField) {
  auto why = [](const std::string& spec) {
    try {
      builtin::parseStyle(spec);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  auto expect = [&](const std::string& spec, std::initializer_list<const char*> words) {
    const std::string w = why(spec);
    for (const char* word : words) EXPECT_NE(w.find(word), std::string::npos) << spec << ": " << w;
  };
  expect("builtin:seed=abc", {"seed", "abc", "non-negative integer"});
  expect("builtin:seed=-1", {"seed", "-1"});
  expect("builtin:seed=3x", {"seed", "3x"});
  expect("builtin:seed=", {"seed"});
  expect("builtin:hat=1", {"unknown key 'hat'", "accessory"});
  expect("builtin:hair=bob", {"hair", "bob", "ponytail"});
  expect("builtin:height=2", {"height", "outside"});
  expect("builtin:girth=wide", {"girth", "not a number"});
  expect("builtin:color.shirt=blue", {"color.shirt", "#rrggbb"});
  expect("builtin:color.cape=#000000", {"color.cape", "cape"});
  expect("builtin:buns=3", {"buns"});
  expect("builtin:seed", {"KEY=VALUE"});
  expect("builtin;seed=1", {"builtin"});
  expect("builtin:costume=/nonexistent/costume.json", {"/nonexistent/costume.json"});
  test::TempDir dir;
  std::ofstream(dir.str("bad.json")) << R"({"hair": "long", "colour": {"skin": "#000000"}})";
  expect("builtin:costume=" + dir.str("bad.json"), {"bad.json", "unknown key 'colour'"});
  std::ofstream(dir.str("bad2.json")) << R"({"color": {"skin": [1, 2]}})";
  expect("builtin:costume=" + dir.str("bad2.json"), {"bad2.json", "color.skin", "[r, g, b]"});
  EXPECT_THROW(loadActor("builtin:seed=x", {}), Error);
}

}  // namespace
}  // namespace mugen::studio
