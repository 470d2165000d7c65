#include "capture/calibrate/board.h"

#include <gtest/gtest.h>

#include <fstream>

#include "core/error.h"
#include "tests/support/test_support.h"

namespace mugen::calib {
namespace {

TEST(BoardSpec, ParsesInlineSpec) {
  const BoardSpec b = parseBoardSpec("checker:9x6:0.1");
  EXPECT_EQ(b.cols, 9);
  EXPECT_EQ(b.rows, 6);
  EXPECT_DOUBLE_EQ(b.square_m, 0.1);
  EXPECT_DOUBLE_EQ(b.margin_m, 0.1);  // one square by default
  EXPECT_DOUBLE_EQ(b.thickness_m, 0);
  const BoardSpec c = parseBoardSpec("checker:7x4:0.025:margin=0.03:thickness=0.004");
  EXPECT_EQ(c.cols, 7);
  EXPECT_DOUBLE_EQ(c.margin_m, 0.03);
  EXPECT_DOUBLE_EQ(c.thickness_m, 0.004);
  EXPECT_EQ(parseBoardSpec(c.text()).text(), c.text());
}

TEST(BoardSpec, ParsesJsonFile) {
  test::TempDir dir;
  std::ofstream(dir.str("b.json")) << R"({"type":"checker","cols":9,"rows":6,"square_m":0.05})";
  const BoardSpec b = parseBoardSpec(dir.str("b.json"));
  EXPECT_EQ(b.cornerCount(), 54);
  EXPECT_DOUBLE_EQ(b.margin_m, 0.05);
}

TEST(BoardSpec, RejectsBadSpecsWithReasons) {
  auto why = [](const std::string& s) {
    try {
      parseBoardSpec(s);
    } catch (const Error& e) {
      EXPECT_NE(e.where().find(s), std::string::npos) << e.what();
      return e.why();
    }
    return std::string("no error");
  };
  EXPECT_NE(why("checker:8x6:0.1").find("symmetric"), std::string::npos);
  EXPECT_NE(why("checker:9x6:-1").find("square size"), std::string::npos);
  EXPECT_NE(why("checker:9*6:0.1").find("COLSxROWS"), std::string::npos);
  EXPECT_NE(why("checker:2x3:0.1").find("3..200"), std::string::npos);
  EXPECT_NE(why("charuco:9x6:0.1").find("checker:"), std::string::npos);
  EXPECT_NE(why("checker:9x6:0.1:colour=red").find("unknown key"), std::string::npos);
  EXPECT_NE(why("checker:9x6:abc").find("not a number"), std::string::npos);
}

TEST(BoardSpec, CornersAndFloorFrame) {
  const BoardSpec b = parseBoardSpec("checker:9x6:0.1");
  EXPECT_TRUE(b.corner(10).isApprox(Eigen::Vector3d(0.1, 0.1, 0)));
  EXPECT_TRUE(BoardSpec::squareIsBlack(-1, -1));
  EXPECT_FALSE(BoardSpec::squareIsBlack(0, -1));
  // Lying face up: the printed face (board -z) looks up, the corners' centre is the origin.
  const Eigen::Isometry3d w = b.worldFromFloorBoard();
  EXPECT_NEAR((w.linear() * Eigen::Vector3d(0, 0, -1) - Eigen::Vector3d::UnitZ()).norm(), 0, 1e-12);
  EXPECT_NEAR(w.linear().determinant(), 1, 1e-12);
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : b.objectPoints()) mean += w * p;
  EXPECT_NEAR((mean / 54).norm(), 0, 1e-12);
  EXPECT_NEAR((w * b.corner(1) - w * b.corner(0)).normalized().x(), 1, 1e-12);  // rows along +X
}

}  // namespace
}  // namespace mugen::calib
