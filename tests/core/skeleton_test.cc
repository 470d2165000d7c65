#include "core/skeleton.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/fileio.h"
#include "tests/core/core_fixtures.h"
#include "tests/support/test_support.h"

namespace mugen {
namespace {

using test::expectError;

void expectSameSkeleton(const Skeleton& a, const Skeleton& b) {
  EXPECT_EQ(a.valid, b.valid);
  ASSERT_EQ(a.nodes.size(), b.nodes.size());
  for (size_t i = 0; i < a.nodes.size(); ++i) {
    EXPECT_EQ(a.nodes[i].position, b.nodes[i].position);
    EXPECT_EQ(a.nodes[i].kind, b.nodes[i].kind);
  }
  ASSERT_EQ(a.parts.size(), b.parts.size());
  for (size_t i = 0; i < a.parts.size(); ++i) {
    EXPECT_EQ(a.parts[i].points, b.parts[i].points);
    EXPECT_EQ(a.parts[i].start_node, b.parts[i].start_node);
    EXPECT_EQ(a.parts[i].end_node, b.parts[i].end_node);
    EXPECT_EQ(a.parts[i].label, b.parts[i].label);
  }
}

TEST(Skeleton, CountsAndCentroid) {
  const Skeleton s = test::makeSkeletonY({1, 2, 0});
  EXPECT_EQ(s.partCount(), 3u);
  EXPECT_EQ(s.pointCount(), 15u);
  EXPECT_EQ(s.endpointCount(), 3);
  EXPECT_EQ(s.junctionCount(), 1);
  // Each limb's 5 points are evenly spaced: its mean is the limb's midpoint.
  Eigen::Vector3f expect = Eigen::Vector3f::Zero();
  for (int k = 1; k <= 3; ++k) expect += (s.nodes[0].position + s.nodes[k].position) / 2;
  expect /= 3;
  EXPECT_LT((s.centroid() - expect).norm(), 1e-6);
  EXPECT_EQ(Skeleton{}.centroid(), Eigen::Vector3f::Zero());
  EXPECT_NO_THROW(s.validate("y"));
}

TEST(Skeleton, JsonRoundTripIsExact) {
  Skeleton s = test::makeSkeletonY({0.1f, -0.3f, 1e-3f});
  s.nodes.push_back({{7, 8, 9}, SkeletonNode::Kind::kIsolated});
  s.parts.push_back({{{7, 8, 9}}, 4, 4, "blob"});
  s.valid = false;
  const nlohmann::json j = toJson(s);
  // Through text, as it is stored.
  const Skeleton back = skeletonFromJson(nlohmann::json::parse(j.dump()), "s.json");
  expectSameSkeleton(s, back);
  EXPECT_EQ(j["nodes"][0]["kind"], "junction");
  EXPECT_EQ(j["parts"][1]["label"], "right_arm");
  EXPECT_FALSE(j["parts"][2].contains("label"));  // empty labels are left out
}

TEST(Skeleton, ValidateNamesPartAndReason) {
  Skeleton s = test::makeSkeletonY();
  s.parts[1].end_node = 9;
  expectError([&] { s.validate("frame 3"); }, {"frame 3", "part 1", "end node 9", "out of range"});
  s = test::makeSkeletonY();
  s.parts[2].start_node = -1;
  expectError([&] { s.validate("w"); }, {"part 2", "start node -1"});
  s = test::makeSkeletonY();
  s.parts[0].points.clear();
  expectError([&] { s.validate("w"); }, {"part 0", "no points"});
  s = test::makeSkeletonY();
  s.parts[0].points.back().x() += 0.01f;
  expectError([&] { s.validate("w"); }, {"part 0", "not at its end node 1"});
  s = test::makeSkeletonY();
  s.parts[2].points[0].z() = NAN;
  expectError([&] { s.validate("w"); }, {"part 2", "not finite"});
}

TEST(Skeleton, BadJsonNamesTheField) {
  using nlohmann::json;
  const json good = toJson(test::makeSkeletonY());
  auto bad = [&](auto mutate, std::initializer_list<std::string> needles) {
    json j = good;
    mutate(j);
    expectError([&] { skeletonFromJson(j, "skel.json"); }, needles);
  };
  bad([](json& j) { j.erase("nodes"); }, {"skel.json", "missing field 'nodes'"});
  bad([](json& j) { j["parts"] = 3; }, {"skel.json field parts", "not an array"});
  bad([](json& j) { j["nodes"][2]["kind"] = "elbow"; }, {"nodes[2].kind", "elbow"});
  bad([](json& j) { j["nodes"][1]["position"] = {1, 2}; }, {"nodes[1].position", "3 numbers"});
  bad([](json& j) { j["nodes"][1]["position"][0] = "x"; }, {"nodes[1].position", "not a number"});
  bad([](json& j) { j["parts"][0]["points"][3] = {1, nullptr, 2}; }, {"parts[0].points[3]"});
  bad([](json& j) { j["parts"][1]["start_node"] = 1.5; }, {"parts[1].start_node", "not an integer"});
  bad([](json& j) { j["parts"][1]["end_node"] = 17; }, {"part 1", "end node 17", "out of range"});
  bad([](json& j) { j["valid"] = "yes"; }, {"field valid", "not a boolean"});
  bad([](json& j) { j = json::array(); }, {"not a JSON object"});
}

TEST(Skeleton, TruncatedAndCorruptedFilesNameFileAndOffset) {
  test::TempDir dir;
  const std::string text = toJson(test::makeSkeletonY()).dump();
  const std::string p = dir.str("skel.json");
  auto load = [&] { return skeletonFromJson(readJsonFile(p), p); };
  for (size_t n = 0; n < text.size(); n += 3) {
    test::writeText(p, text.substr(0, n));
    SCOPED_TRACE("truncated to " + std::to_string(n));
    expectError(load, {p, "offset", "invalid JSON"});
  }
  // Corrupting any byte either still parses to a valid skeleton or is a mugen::Error.
  EXPECT_GT(test::corruptEveryByte(text, p, 0x20, load), int(text.size() / 2));
}

}  // namespace
}  // namespace mugen
