// What the libFuzzer harnesses share: readers that take a path get the input through a file in
// a per-process folder on tmpfs, and only mugen::Error counts as a clean refusal. Any other
// exception escapes, and libFuzzer reports it as a crash: bad input must give the project's error.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "core/error.h"
#include "core/utf8.h"

namespace mugen::fuzz {

// /dev/shm/mugen-fuzz-PID (or TMPDIR), created once and removed at exit. Kept on the heap so
// that it outlives the static destructors that run before the exit handler.
inline const std::string& workDir() {
  static const std::string* dir = [] {
    const char* shm = std::filesystem::is_directory("/dev/shm") ? "/dev/shm" : std::getenv("TMPDIR");
    auto* d = new std::string(std::string(shm ? shm : "/tmp") + "/mugen-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(*d);
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(workDir(), ec);
    });
    return d;
  }();
  return *dir;
}

inline std::string path(const std::string& name) { return workDir() + "/" + name; }

// Writes `size` bytes to workDir()/name and returns the path.
inline std::string writeInput(const std::string& name, const uint8_t* data, size_t size) {
  const std::string p = path(name);
  std::FILE* f = std::fopen(p.c_str(), "wb");
  if (!f) std::abort();
  if (size && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
  return p;
}

// A refusal's message must be valid UTF-8, whatever the input held.
inline void checkRefusal(const Error& e) {
  if (!isValidUtf8(e.what())) std::abort();
}

}  // namespace mugen::fuzz

// Runs the body; a mugen::Error is a clean refusal.
#define MUGEN_FUZZ_BODY(...)                   \
  try {                                        \
    __VA_ARGS__;                               \
  } catch (const ::mugen::Error& e) {          \
    ::mugen::fuzz::checkRefusal(e);            \
  }                                            \
  return 0
