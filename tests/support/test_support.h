// Helpers shared by all test binaries.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

namespace mugen::test {

// ../shared/data/<rel>; when the shared folder is absent the calling test is skipped with a
// message (a user's fresh clone has no ../shared).
std::string sharedData(const std::string& rel);
#define MUGEN_REQUIRE_SHARED(var, rel)                                        \
  std::string var = ::mugen::test::sharedData(rel);                           \
  if (!std::filesystem::exists(var)) GTEST_SKIP() << "shared test data absent: " << var

// A fresh empty directory under the build tree, removed at destruction.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  const std::filesystem::path& path() const { return path_; }
  std::string str(const std::string& child = "") const {
    return child.empty() ? path_.string() : (path_ / child).string();
  }

 private:
  std::filesystem::path path_;
};

std::string binDir();      // the build tree (the programs are there)
std::string sourceDir();   // the project root

// Runs a shell command, returns its exit status; output captured into *out when given.
int runCommand(const std::string& cmd, std::string* out = nullptr);

}  // namespace mugen::test
