// Inputs the libFuzzer harnesses (tests/fuzz) found crashing a core reader, kept in
// tests/fuzz/regressions/<harness>/: each is now refused with the project's error.
#include <gtest/gtest.h>

#include <filesystem>

#include "core/error.h"
#include "core/rig.h"
#include "core/utf8.h"
#include "tests/support/test_support.h"

namespace fs = std::filesystem;
using namespace mugen;

namespace {

std::vector<std::string> regressions(const std::string& harness) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(test::sourceDir() + "/tests/fuzz/regressions/" + harness))
    out.push_back(e.path().string());
  EXPECT_FALSE(out.empty()) << harness;
  return out;
}

template <typename F>
void expectRefused(const std::string& path, F read) {
  try {
    read();
    ADD_FAILURE() << path << ": accepted";
  } catch (const Error& e) {
    EXPECT_TRUE(isValidUtf8(e.what())) << path;
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << path << ": escaped as " << typeid(e).name() << ": " << e.what();
  }
}

}  // namespace

// OpenCV's YAML parser let std::length_error through on an absurd size, and looped forever on
// text after the document marker "---".
TEST(FuzzRegressions, OpenCvCalibrationsAreRefusedWithTheProjectError) {
  for (const auto& p : regressions("opencv_calibration"))
    expectRefused(p, [&] { importOpenCvCamera(p, "cam", 0.001, {}, 640, 480); });
}
