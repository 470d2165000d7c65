// Test helper: damaging a file in place, for the readers' corruption tests.
#pragma once

#include <fstream>
#include <stdexcept>
#include <string>

namespace mugen::test {

// XORs the byte at `offset` (from the file's start, or its end when negative) with `mask`.
inline void flipFileByte(const std::string& path, long offset, unsigned char mask = 0x5A) {
  std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
  if (!f) throw std::runtime_error("cannot open " + path);
  const auto from = offset < 0 ? std::ios::end : std::ios::beg;
  f.seekg(offset, from);
  char c;
  f.read(&c, 1);
  c = static_cast<char>(c ^ static_cast<char>(mask));
  f.seekp(offset, from);
  f.write(&c, 1);
}

}  // namespace mugen::test
