// Moving realtime buffer stamps onto the steady clock: the pair of clock readings must not
// carry a preemption between the reads (the cause of a take whose camera slipped one frame set
// mid-take under load: CaptureRecord.WriteFailureEndsTheTakeCleanly, set 20 holding frame 24).
#include <gtest/gtest.h>

#include <cmath>
#include <ctime>
#include <vector>

#include "capture/camera/camera.h"

using namespace mugen::capture;

namespace {
// A scripted pair of clocks: the steady clock is the realtime clock minus 1000 s, and each read
// advances time by 1 us, plus a scripted stall before chosen reads (a preempted thread).
struct ScriptedClocks {
  double real_now = 5000.0;
  std::vector<double> stall_before_read;  // indexed by read number (steady and real alike)
  size_t reads = 0;
  double tick() {
    if (reads < stall_before_read.size()) real_now += stall_before_read[reads];
    ++reads;
    real_now += 1e-6;
    return real_now;
  }
  double steady() { return tick() - 1000.0; }
  double real() { return tick(); }
};
}  // namespace

TEST(ClockPair, APreemptionBetweenTheReadsDoesNotShiftTheOffset) {
  ScriptedClocks c;
  c.stall_before_read = {0, 0.030};  // 30 ms between the first steady read and the real read
  // The old way, one steady read then one real read, would be 30 ms off:
  {
    ScriptedClocks old = c;
    const double s = old.steady(), r = old.real();
    EXPECT_NEAR(s - r, -1000.0 - 0.030, 1e-5);
  }
  const ClockPair p = readClockPair([&] { return c.steady(); }, [&] { return c.real(); });
  EXPECT_LE(p.bracket_s, 50e-6);
  // A buffer stamped at realtime 5000.5 happened at steady 4000.5.
  EXPECT_NEAR(p.toSteady(5000.5), 4000.5, 50e-6);
}

TEST(ClockPair, KeepsTheNarrowestBracketWhenEveryReadIsStalled) {
  ScriptedClocks c;
  // Every try is preempted; the third least (1 ms), so its midpoint is within 0.5 ms.
  for (double s : {0.020, 0.010, 0.001, 0.015}) {
    c.stall_before_read.push_back(0);
    c.stall_before_read.push_back(s);
    c.stall_before_read.push_back(0);
  }
  const ClockPair p = readClockPair([&] { return c.steady(); }, [&] { return c.real(); }, 50e-6, 4);
  EXPECT_NEAR(p.bracket_s, 0.001 + 2e-6, 1e-7);
  EXPECT_NEAR(p.toSteady(5000.5), 4000.5, 0.5 * p.bracket_s + 1e-6);
}

TEST(ClockPair, TheMachinesClocksAgree) {
  // On this machine: the bracket is tight and a realtime stamp taken now maps to now.
  const ClockPair p = readClockPair();
  EXPECT_LT(p.bracket_s, 0.005);
  timespec ts{};
  ::clock_gettime(CLOCK_REALTIME, &ts);
  const double mapped = p.toSteady(static_cast<double>(ts.tv_sec) + 1e-9 * ts.tv_nsec);
  EXPECT_NEAR(mapped, steadySeconds(), 0.005);
}
