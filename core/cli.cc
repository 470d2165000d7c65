#include "core/cli.h"

#include <cstdio>
#include <exception>

#include "core/error.h"

namespace mugen {

int runMain(const std::string& tool, const std::function<int()>& body) {
  try {
    return body();
  } catch (const Error& e) {
    std::fprintf(stderr, "mugen-%s: error: %s\n", tool.c_str(), e.what());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mugen-%s: error: %s\n", tool.c_str(), e.what());
  }
  return 1;
}

}  // namespace mugen
