// The built-in humanoid: its size, a closed single-piece skin in every frame of every motion,
// motions that differ from each other, regions dressed differently.
#include <gtest/gtest.h>

#include <set>

#include "capture/studio/actor.h"
#include "capture/studio/builtin_body.h"
#include "core/error.h"

namespace mugen::studio {
namespace {

const Actor& actor() {
  static const std::unique_ptr<Actor> a = loadActor("builtin", ActorPlacement{});
  return *a;
}

TEST(BuiltinActor, HasFiveNamedMotions) {
  std::set<std::string> names;
  for (const auto& m : actor().motions()) {
    names.insert(m.name);
    EXPECT_GT(m.duration_s, 0.5);
  }
  EXPECT_EQ(names, (std::set<std::string>{"idle", "walk", "wave", "jump", "crouch"}));
}

TEST(BuiltinActor, StandsAboutOneSeventyFiveOnTheFloor) {
  const PosedActor p = actor().pose("idle", 0);
  const auto box = p.mesh.bounds();
  RecordProperty("height_m", std::to_string(box.sizes().z()));
  RecordProperty("vertices", std::to_string(p.mesh.vertexCount()));
  EXPECT_NEAR(box.sizes().z(), 1.75, 0.03);
  EXPECT_NEAR(box.min().z(), 0.0, 0.01);
  ASSERT_EQ(p.joints.size(), p.joint_positions.size());
  ASSERT_EQ(p.joints.size(), static_cast<size_t>(builtin::kJointCount));
  for (size_t j = 0; j < p.joints.size(); ++j) EXPECT_LT(p.joints[j].parent, static_cast<int>(j));
  EXPECT_GT(p.mesh.signedVolume(), 0.04);  // outward wound, a person's volume (~0.07 m^3)
  EXPECT_LT(p.mesh.signedVolume(), 0.12);
}

TEST(BuiltinActor, FacesMinusYWithItsLeftTowardsPlusX) {
  const PosedActor p = actor().pose("idle", 0);
  Eigen::Vector3d forward = p.joint_positions[builtin::kLToe] - p.joint_positions[builtin::kLAnkle];
  forward.z() = 0;
  const Eigen::Vector3d left = p.joint_positions[builtin::kLHandEnd] - p.joint_positions[builtin::kRHandEnd];
  EXPECT_LT(forward.normalized().y(), -0.9);
  EXPECT_GT(left.x(), 0.5);
  EXPECT_GT(Eigen::Vector3d::UnitZ().cross(forward.normalized()).dot(left), 0.5);
}

TEST(BuiltinActor, PlacementScalesTurnsAndMoves) {
  const ActorPlacement place{.height_m = 1.5, .x = 1, .y = 2, .yaw_deg = 90};
  auto a = loadActor("builtin", place);
  const PosedActor p = a->pose("idle", 0);
  const auto box = p.mesh.bounds();
  EXPECT_NEAR(box.sizes().z(), 1.5, 0.01);
  EXPECT_NEAR(box.min().z(), 0.0, 0.01);
  // Turned 90 degrees about +Z it faces +X, so its left hand (rest +X) is now at +Y.
  const auto& lh = p.joint_positions[builtin::kLHandEnd];
  const auto& rh = p.joint_positions[builtin::kRHandEnd];
  EXPECT_GT(lh.y(), rh.y() + 0.5);
  // The footprint's centre (feet reach forward, so the hands are a little behind it) at (1, 2).
  EXPECT_NEAR(0.5 * (box.min().x() + box.max().x()), 1.0, 1e-3);
  EXPECT_NEAR(0.5 * (box.min().y() + box.max().y()), 2.0, 1e-3);
  EXPECT_NEAR(0.5 * (lh.y() + rh.y()), 2.0, 0.02);
}

TEST(BuiltinActor, EveryMotionGivesAClosedSingleComponentMeshInEveryFrame) {
  for (const auto& m : actor().motions()) {
    for (int f = 0; f < 30; ++f) {
      const double t = m.duration_s * f / 30;
      const PosedActor p = actor().pose(m.name, t);
      ASSERT_TRUE(p.mesh.isClosed()) << m.name << " t=" << t;
      ASSERT_EQ(p.mesh.connectedComponents(), 1) << m.name << " t=" << t;
      ASSERT_TRUE(p.mesh.positions.front().allFinite());
    }
  }
}

TEST(BuiltinActor, MotionsDifferFromEachOther) {
  const auto motions = actor().motions();
  // Joint positions of every motion at ten instants of one second.
  const int kTimes = 10;
  std::vector<std::vector<std::vector<Eigen::Vector3d>>> joints(motions.size());
  for (size_t m = 0; m < motions.size(); ++m)
    for (int k = 0; k < kTimes; ++k)
      joints[m].push_back(actor().pose(motions[m].name, 0.05 + k * 0.1).joint_positions);
  double smallest = 1e9;
  std::string closest;
  for (size_t a = 0; a < motions.size(); ++a)
    for (size_t b = a + 1; b < motions.size(); ++b) {
      // Mean joint displacement, averaged over the instants.
      double sum = 0;
      for (int k = 0; k < kTimes; ++k) {
        double d = 0;
        for (size_t j = 0; j < joints[a][k].size(); ++j) d += (joints[a][k][j] - joints[b][k][j]).norm();
        sum += d / joints[a][k].size();
      }
      const double mean = sum / kTimes;
      if (mean < smallest) {
        smallest = mean;
        closest = motions[a].name + "/" + motions[b].name;
      }
      EXPECT_GT(mean, 0.10) << motions[a].name << " vs " << motions[b].name;
    }
  RecordProperty("closest_pair", closest);
  RecordProperty("closest_mean_joint_displacement_m", std::to_string(smallest));
}

TEST(BuiltinActor, MotionsMoveOverTime) {
  for (const auto& m : actor().motions()) {
    const PosedActor a = actor().pose(m.name, 0.1 * m.duration_s);
    double most = 0;
    for (int k = 2; k < 10; ++k) {
      const PosedActor b = actor().pose(m.name, 0.1 * k * m.duration_s);
      for (size_t j = 0; j < a.joint_positions.size(); ++j)
        most = std::max(most, (a.joint_positions[j] - b.joint_positions[j]).norm());
    }
    EXPECT_GT(most, 0.05) << m.name;
  }
}

TEST(BuiltinActor, RegionsAreDressedDifferently) {
  const PosedActor p = actor().pose("idle", 0);
  std::set<Rgb> colours(p.mesh.colors.begin(), p.mesh.colors.end());
  EXPECT_EQ(colours.size(), 5u);  // skin, hair, shirt, trousers, shoes
  // The lowest vertex wears a shoe, the highest has hair, the chest a shirt.
  size_t lowest = 0, highest = 0;
  for (size_t v = 0; v < p.mesh.vertexCount(); ++v) {
    if (p.mesh.positions[v].z() < p.mesh.positions[lowest].z()) lowest = v;
    if (p.mesh.positions[v].z() > p.mesh.positions[highest].z()) highest = v;
  }
  EXPECT_EQ(p.mesh.colors[lowest], builtin::regionColor(builtin::Region::kShoes));
  EXPECT_EQ(p.mesh.colors[highest], builtin::regionColor(builtin::Region::kHair));
}

TEST(BuiltinActor, UnknownMotionListsTheKnownOnes) {
  try {
    actor().pose("moonwalk", 0);
    FAIL() << "no error";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("moonwalk"), std::string::npos) << what;
    EXPECT_NE(what.find("idle, walk, wave, jump, crouch"), std::string::npos) << what;
  }
}

TEST(BuiltinActor, BadPlacementIsRefused) {
  ActorPlacement place;
  place.height_m = -1;
  EXPECT_THROW(loadActor("builtin", place), Error);
}

}  // namespace
}  // namespace mugen::studio
