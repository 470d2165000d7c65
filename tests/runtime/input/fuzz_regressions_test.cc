// Inputs the libFuzzer harnesses (tests/fuzz) found crashing the input recording reader, kept in
// tests/fuzz/regressions/replay/: each is now refused with the project's error.
#include <gtest/gtest.h>

#include <filesystem>

#include "core/error.h"
#include "runtime/input/replay.h"
#include "tests/support/test_support.h"

namespace fs = std::filesystem;
using namespace mugen;

// A header whose "format" was a number threw nlohmann's type_error out of readRecording.
TEST(FuzzRegressions, InputRecordingsAreRefusedWithTheProjectError) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(test::sourceDir() + "/tests/fuzz/regressions/replay")) {
    ++n;
    const std::string p = e.path().string();
    try {
      runtime::input::readRecording(p);
      ADD_FAILURE() << p << ": accepted";
    } catch (const Error& err) {
      EXPECT_NE(std::string(err.what()).find("not a mugen input recording"), std::string::npos) << err.what();
    } catch (const std::exception& err) {
      ADD_FAILURE() << p << ": escaped as " << err.what();
    }
  }
  EXPECT_GT(n, 0);
}
