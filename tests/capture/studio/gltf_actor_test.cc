// glTF actors on the shared third-party assets: sizes as stored and after --height, feet
// alternating in Soldier's Walk, RobotExpressive's rigid and skinned parts, textures, errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cstring>
#include <cmath>
#include <fstream>
#include <random>
#include <set>

#include "capture/studio/actor.h"
#include "capture/studio/gltf_actor.h"
#include "capture/studio/gltf_asset.h"
#include "core/error.h"
#include "tests/support/test_support.h"

namespace mugen::studio {
namespace {

int jointIndex(const PosedActor& p, const std::string& name) {
  for (size_t i = 0; i < p.joints.size(); ++i)
    if (p.joints[i].name == name) return static_cast<int>(i);
  ADD_FAILURE() << "no joint " << name;
  return 0;
}

double height(const PosedActor& p) {
  const auto box = p.mesh.bounds();
  return box.max().z() - box.min().z();
}

TEST(GltfActor, SoldierIsAboutTwentyOneCentimetresAsStored) {
  MUGEN_REQUIRE_SHARED(path, "gltf/Soldier.glb");
  GltfActor actor(readGltf(path), ActorPlacement{});
  const double h = actor.referenceBounds().sizes().z();
  RecordProperty("stored_height_m", std::to_string(h));
  EXPECT_NEAR(h, 0.21, 0.02);
  std::set<std::string> names;
  for (const auto& m : actor.motions()) names.insert(m.name);
  EXPECT_EQ(names, (std::set<std::string>{"Idle", "Run", "TPose", "Walk"}));
  for (const auto& m : actor.motions())
    if (m.name == "Walk") {
      EXPECT_NEAR(m.duration_s, 1.0, 0.01);
    }
}

TEST(GltfActor, SoldierScaledToHeightStaysHumanSizedOverWalk) {
  MUGEN_REQUIRE_SHARED(path, "gltf/Soldier.glb");
  ActorPlacement place;
  place.height_m = 1.8;
  place.x = 0.3;
  place.y = -0.2;
  auto actor = loadActor(path, place);
  const auto* gltf = dynamic_cast<const GltfActor*>(actor.get());
  ASSERT_NE(gltf, nullptr);
  const PosedActor rest = gltf->restPose();
  EXPECT_NEAR(height(rest), 1.8, 1e-3);
  EXPECT_NEAR(rest.mesh.bounds().min().z(), 0.0, 1e-4);  // feet on the floor
  EXPECT_NEAR(rest.mesh.bounds().center().x(), 0.3, 1e-3);
  EXPECT_NEAR(rest.mesh.bounds().center().y(), -0.2, 1e-3);
  double lo = 1e9, hi = 0, floor_lo = 1e9, floor_hi = -1e9;
  for (int f = 0; f < 30; ++f) {
    const PosedActor p = actor->pose("Walk", f / 30.0);
    ASSERT_EQ(p.mesh.vertexCount(), 7325u + 109u);
    lo = std::min(lo, height(p));
    hi = std::max(hi, height(p));
    floor_lo = std::min<double>(floor_lo, p.mesh.bounds().min().z());
    floor_hi = std::max<double>(floor_hi, p.mesh.bounds().min().z());
  }
  RecordProperty("walk_height_min_m", std::to_string(lo));
  RecordProperty("walk_height_max_m", std::to_string(hi));
  EXPECT_GE(lo, 1.7);
  EXPECT_LE(hi, 1.9);
  EXPECT_GT(floor_lo, -0.1);  // the feet stay near the floor while walking
  EXPECT_LT(floor_hi, 0.1);
}

TEST(GltfActor, SoldierFeetAlternateDuringWalk) {
  MUGEN_REQUIRE_SHARED(path, "gltf/Soldier.glb");
  ActorPlacement place;
  place.height_m = 1.8;
  auto actor = loadActor(path, place);
  // The asset faces glTF -Z: +Y in the studio.
  const Eigen::Vector3d forward(0, 1, 0);
  double most_left_ahead = -1e9, most_right_ahead = 1e9;
  for (int f = 0; f < 30; ++f) {
    const PosedActor p = actor->pose("Walk", f / 30.0);
    const double ahead = (p.joint_positions[jointIndex(p, "mixamorig:LeftFoot")] -
                          p.joint_positions[jointIndex(p, "mixamorig:RightFoot")])
                             .dot(forward);
    most_left_ahead = std::max(most_left_ahead, ahead);
    most_right_ahead = std::min(most_right_ahead, ahead);
  }
  RecordProperty("left_ahead_max_m", std::to_string(most_left_ahead));
  RecordProperty("right_ahead_max_m", std::to_string(-most_right_ahead));
  EXPECT_GT(most_left_ahead, 0.15);
  EXPECT_LT(most_right_ahead, -0.15);
}

TEST(GltfActor, SoldierIsNotMirroredAndIsTextured) {
  MUGEN_REQUIRE_SHARED(path, "gltf/Soldier.glb");
  ActorPlacement place;
  place.height_m = 1.8;
  auto actor = loadActor(path, place);
  const PosedActor p = actor->pose("TPose", 0);
  auto at = [&](const char* name) { return p.joint_positions[jointIndex(p, name)]; };
  // Toes point forward; a person's left is then up x forward (a mirrored import would flip it).
  // This asset faces glTF -Z, so +Y in the studio at yaw 0.
  Eigen::Vector3d forward = at("mixamorig:LeftToeBase") - at("mixamorig:LeftFoot");
  forward.z() = 0;
  const Eigen::Vector3d left = at("mixamorig:LeftHand") - at("mixamorig:RightHand");
  EXPECT_GT(Eigen::Vector3d::UnitZ().cross(forward.normalized()).dot(left), 1.0);
  EXPECT_GT(forward.normalized().y(), 0.9);
  EXPECT_GT(at("mixamorig:Head").z(), 1.4);
  ASSERT_EQ(p.uvs.size(), p.mesh.vertexCount());
  ASSERT_EQ(p.triangle_material.size(), p.mesh.triangleCount());
  ASSERT_EQ(p.materials.size(), 2u);
  for (const auto& m : p.materials) {
    EXPECT_FALSE(m.texture.empty());
    EXPECT_EQ(m.texture.data.size(), m.texture.expectedSize());
  }
  std::set<Rgb> colours(p.mesh.colors.begin(), p.mesh.colors.end());
  EXPECT_GT(colours.size(), 200u);  // sampled from the texture, not one flat colour
  ASSERT_EQ(p.mesh.normals.size(), p.mesh.vertexCount());
  for (const auto& n : p.mesh.normals) ASSERT_NEAR(n.norm(), 1.0, 1e-3);
}

TEST(GltfActor, RobotWaveHasRigidAndSkinnedPartsAndWaves) {
  MUGEN_REQUIRE_SHARED(path, "gltf/RobotExpressive.glb");
  GltfAsset asset = readGltf(path);
  size_t expected_vertices = 0, rigid = 0, skinned = 0;
  for (const GltfNode& n : asset.nodes) {
    if (n.mesh < 0) continue;
    for (const GltfPrimitive& p : asset.meshes[n.mesh].primitives) {
      expected_vertices += p.positions.size();
      (n.skin >= 0 ? skinned : rigid) += p.positions.size();
    }
  }
  EXPECT_EQ(asset.meshes.size(), 19u);
  EXPECT_EQ(asset.skins.size(), 4u);
  EXPECT_GT(rigid, 0u);
  EXPECT_GT(skinned, 0u);

  const GltfActor stored(asset, ActorPlacement{});
  RecordProperty("stored_height_m", std::to_string(stored.referenceBounds().sizes().z()));
  EXPECT_NEAR(stored.referenceBounds().sizes().z(), 4.4, 0.3);
  EXPECT_EQ(stored.motions().size(), 14u);

  ActorPlacement place;
  place.height_m = 1.5;
  const GltfActor actor(std::move(asset), place);
  EXPECT_NEAR(height(actor.restPose()), 1.5, 1e-3);
  const PosedActor first = actor.pose("Wave", 0);
  EXPECT_EQ(first.mesh.vertexCount(), expected_vertices);
  // The skin's hand joints are the palms (the HandR/HandL nodes only hold the hand meshes).
  const int hand = jointIndex(first, "Palm2R");
  const int other = jointIndex(first, "Palm2L");
  double hand_travel = 0, other_travel = 0;
  for (int f = 0; f < 30; ++f) {
    const PosedActor p = actor.pose("Wave", f * 1.83 / 30);
    ASSERT_EQ(p.mesh.vertexCount(), expected_vertices);
    EXPECT_GT(height(p), 1.2);
    EXPECT_LT(height(p), 2.0);
    hand_travel = std::max(hand_travel, (p.joint_positions[hand] - first.joint_positions[hand]).norm());
    other_travel = std::max(other_travel, (p.joint_positions[other] - first.joint_positions[other]).norm());
  }
  RecordProperty("waving_hand_travel_m", std::to_string(hand_travel));
  RecordProperty("other_hand_travel_m", std::to_string(other_travel));
  EXPECT_GT(hand_travel, 0.15);
  EXPECT_GT(hand_travel, 2 * other_travel);  // one arm waves, not the whole body
  // No textures: material colours, three of them (Grey, Main, Black).
  EXPECT_TRUE(first.uvs.empty());
  std::set<Rgb> colours(first.mesh.colors.begin(), first.mesh.colors.end());
  EXPECT_EQ(colours.size(), 3u);
}

TEST(GltfActor, UnknownMotionListsTheKnownOnes) {
  MUGEN_REQUIRE_SHARED(path, "gltf/Soldier.glb");
  auto actor = loadActor(path, ActorPlacement{});
  try {
    actor->pose("Moonwalk", 0);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("Moonwalk"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("Idle, Run, TPose, Walk"), std::string::npos) << e.what();
    EXPECT_NE(e.where().find("Soldier.glb"), std::string::npos);
  }
}

void expectBadFile(const std::string& path, const std::string& why_part) {
  try {
    loadActor(path, ActorPlacement{});
    FAIL() << "no error for " << path;
  } catch (const Error& e) {
    EXPECT_NE(e.where().find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(why_part), std::string::npos) << e.what();
  }
}

void writeBytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

std::string readBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

TEST(GltfActor, BadFilesGiveClearErrors) {
  test::TempDir dir;
  expectBadFile(dir.str("absent.glb"), "no such file");
  writeBytes(dir.str("garbage.glb"), std::string(1000, '\x5a'));
  expectBadFile(dir.str("garbage.glb"), "not a glTF file");
  writeBytes(dir.str("empty.glb"), "");
  expectBadFile(dir.str("empty.glb"), "empty");
  writeBytes(dir.str("bad.gltf"), "{\"asset\": {\"version\": \"2.0\"}, \"nodes\": [ {\"mesh\": 7} ]");
  expectBadFile(dir.str("bad.gltf"), "glTF");
  writeBytes(dir.str("nomesh.gltf"), "{\"asset\": {\"version\": \"2.0\"}, \"nodes\": [ {\"name\": \"a\"} ]}");
  expectBadFile(dir.str("nomesh.gltf"), "no triangle meshes");
}

TEST(GltfActor, TruncatedAndCorruptedGlbGiveClearErrors) {
  MUGEN_REQUIRE_SHARED(path, "gltf/Soldier.glb");
  const std::string bytes = readBytes(path);
  test::TempDir dir;
  writeBytes(dir.str("half.glb"), bytes.substr(0, bytes.size() / 2));
  expectBadFile(dir.str("half.glb"), "glTF");
  writeBytes(dir.str("header.glb"), bytes.substr(0, 30));
  expectBadFile(dir.str("header.glb"), "glTF");
  // The JSON chunk scrambled in the middle.
  std::string scrambled = bytes;
  for (size_t i = 400; i < 900; ++i) scrambled[i] = '#';
  writeBytes(dir.str("scrambled.glb"), scrambled);
  expectBadFile(dir.str("scrambled.glb"), "glTF");
}

// Mutated copies of a real asset (digits changed in the JSON chunk, bytes overwritten anywhere,
// cut short): each either loads and poses or gives a mugen::Error, never another exception.
TEST(GltfActor, MutatedAssetsLoadOrFailCleanly) {
  MUGEN_REQUIRE_SHARED(path, "gltf/RobotExpressive.glb");
  const std::string bytes = readBytes(path);
  ASSERT_GT(bytes.size(), 20u);
  uint32_t json_length = 0;
  std::memcpy(&json_length, &bytes[12], 4);
  ASSERT_LT(json_length + 20u, bytes.size());
  test::TempDir dir;
  const std::string file = dir.str("mutated.glb");
  std::mt19937 rng(12345);
  int loaded = 0, refused = 0;
  for (int i = 0; i < 60; ++i) {
    std::string b = bytes;
    switch (i % 3) {
      case 0:
        for (int k = 0; k < 4; ++k) {
          const size_t at = 20 + rng() % json_length;
          if (std::isdigit(static_cast<unsigned char>(b[at]))) b[at] = static_cast<char>('0' + rng() % 10);
        }
        break;
      case 1:
        for (int k = 0; k < 16; ++k) b[rng() % b.size()] = static_cast<char>(rng());
        break;
      case 2:
        b.resize(rng() % b.size());
        break;
    }
    writeBytes(file, b);
    try {
      auto actor = loadActor(file, ActorPlacement{1.5});
      for (const auto& m : actor->motions()) actor->pose(m.name, 0.4);
      ++loaded;
    } catch (const Error& e) {
      EXPECT_NE(e.where().find(file), std::string::npos) << e.what();
      ++refused;
    }
  }
  RecordProperty("loaded", loaded);
  RecordProperty("refused", refused);
  EXPECT_GT(refused, 20);
}

}  // namespace
}  // namespace mugen::studio
