// Checks a take recorded from stamped, free-running Aravis fake cameras (capture/aravis/
// test_pattern.h): every image exactly what its camera sent, every camera's frame in a set
// exposed at the same tick (the set's moment), and nothing a camera produced missing. A set may
// lack a camera only where that camera produced no frame: its fake's thread woke a whole period
// late and skipped the tick (on a shared VM the whole machine stalls now and then), which its
// frame counter shows by running on without a gap.
#pragma once

#include <gtest/gtest.h>

#include <optional>
#include <string>
#include <vector>

#include "capture/aravis/test_pattern.h"
#include "core/take.h"

namespace mugen::test {

struct StampedTakeGaps {
  size_t absent = 0;   // (set, camera) places without a frame
  size_t skipped = 0;  // of those between a camera's frames, ticks its fake skipped
};

inline StampedTakeGaps expectStampedTakeIntact(const TakeReader& r, uint32_t sets_at_least,
                                               const std::string& context) {
  SCOPED_TRACE(context);
  EXPECT_GE(r.frameCount(), sets_at_least);
  const size_t n = r.cameraCount();
  const bool failed_before = ::testing::Test::HasFailure();
  std::optional<int64_t> base;  // the tick of set 0
  std::vector<std::optional<capture::aravis::Stamp>> prev(n);
  StampedTakeGaps gaps;
  for (uint32_t s = 0; s < r.frameCount(); ++s) {
    const auto set = r.readSet(s);
    for (size_t c = 0; c < n; ++c) {
      if (!set[c]) {
        ++gaps.absent;  // judged by the camera's next frame
        continue;
      }
      capture::aravis::Stamp st;
      const std::string why = capture::aravis::checkStamped(*set[c], &st);
      EXPECT_EQ(why, "") << "set " << s << " camera " << c;
      if (!why.empty()) return gaps;
      EXPECT_EQ(st.camera, c) << "set " << s;
      if (!base) base = static_cast<int64_t>(st.tick) - s;
      EXPECT_EQ(static_cast<int64_t>(st.tick), *base + s)
          << "set " << s << " camera " << c << ": exposed at another moment than the set's";
      if (prev[c]) {
        EXPECT_EQ(st.frame, prev[c]->frame + 1)
            << "set " << s << " camera " << c << ": a frame the camera produced is missing";
        if (st.tick > prev[c]->tick + 1) gaps.skipped += st.tick - prev[c]->tick - 1;
      }
      prev[c] = st;
      if (!failed_before && ::testing::Test::HasFailure()) return gaps;  // the first is enough
    }
  }
  for (size_t c = 0; c < n; ++c) EXPECT_TRUE(prev[c].has_value()) << "camera " << c << " has no frame";
  if (gaps.skipped) std::cout << context << ": " << gaps.skipped << " ticks skipped by the fake cameras\n";
  return gaps;
}

}  // namespace mugen::test
