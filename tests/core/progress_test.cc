#include "core/progress.h"

#include <gtest/gtest.h>

#include <string>

namespace {

size_t count(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

// Under ctest stderr/stdout are not terminals, so progress goes to the log: the final count must
// be logged exactly once however the work ends (last tick, then finish or destruction).
TEST(Progress, LogsTheFinalLineOnce) {
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  {
    mugen::Progress p("carving test", 3);
    p.tick();
    p.tick();
    p.tick();
    p.finish();
  }
  const std::string out = testing::internal::GetCapturedStdout() + testing::internal::GetCapturedStderr();
  EXPECT_EQ(count(out, "carving test: 3/3 done"), 1u) << out;
}

}  // namespace
