// Helpers shared by all test binaries.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <initializer_list>
#include <string>

#include "core/error.h"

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

// Runs f, which must throw a mugen::Error; returns its message ("" and a failure when nothing is
// thrown).
template <typename F>
std::string expectError(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected a mugen::Error";
  return "";
}

// Runs f, which must throw a mugen::Error whose message mentions every needle (what failed, where).
template <typename F>
void expectError(F&& f, std::initializer_list<std::string> needles) {
  const std::string what = expectError(f);
  for (const auto& n : needles)
    EXPECT_NE(what.find(n), std::string::npos) << "'" << what << "' lacks '" << n << "'";
}

}  // namespace mugen::test
