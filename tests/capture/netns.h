// Aravis discovery broadcasts are forbidden on shared networks: tests that touch Aravis run
// themselves again inside a private network namespace (unshare -n) with loopback up.
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "tests/support/test_support.h"

namespace mugen::test {

inline bool inPrivateNetns() { return std::getenv("MUGEN_IN_NETNS") != nullptr; }

// Re-runs the current test inside `unshare -n`, after `setup` (shell commands, e.g. ip addr
// add). Returns false (and the test should return) when the caller is the outer process.
inline bool enterPrivateNetns(const std::string& setup = "") {
  if (inPrivateNetns()) return true;
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::string filter = std::string(info->test_suite_name()) + "." + info->name();
  std::string probe;
  if (runCommand("unshare -n true", &probe) != 0) {
    ADD_FAILURE() << "cannot create a private network namespace (unshare -n): " << probe;
    return false;
  }
  const std::string cmd = "unshare -n sh -c 'ip link set lo up && " + (setup.empty() ? "" : setup + " && ") +
                          "MUGEN_IN_NETNS=1 exec /proc/" + std::to_string(::getppid() * 0 + ::getpid()) +
                          "/exe --gtest_filter=" + filter + "'";
  std::string out;
  const int rc = runCommand(cmd, &out);
  EXPECT_EQ(rc, 0) << "inside the private network namespace:\n" << out;
  if (rc == 0) std::cout << out.substr(out.size() > 4000 ? out.size() - 4000 : 0);
  return false;
}

}  // namespace mugen::test
