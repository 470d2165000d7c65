// Small file helpers shared by every format: whole-file read, atomic write (temporary name then
// rename, so a failed or killed run leaves no half-written output), CRC-32.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace mugen {

std::vector<uint8_t> readFileBytes(const std::string& path);  // throws mugen::Error
std::string readFileText(const std::string& path);            // throws mugen::Error
nlohmann::json readJsonFile(const std::string& path);         // parse errors name file+byte

// Writes to "<path>.tmp-<pid>", fsyncs, renames over `path`. Throws mugen::Error.
void writeFileAtomic(const std::string& path, std::string_view bytes);
void writeJsonAtomic(const std::string& path, const nlohmann::json& j);

// A file written under a temporary name and renamed into place by commit(); the destructor
// removes the temporary file if commit() was never called.
class AtomicFile {
 public:
  explicit AtomicFile(std::string path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  std::FILE* file() { return f_; }
  const std::string& tempPath() const { return tmp_; }
  const std::string& path() const { return path_; }
  void write(const void* data, size_t n);  // throws mugen::Error on short write
  uint64_t offset() const { return offset_; }
  void commit();  // flush, fsync, close, rename

 private:
  std::string path_, tmp_;
  std::FILE* f_ = nullptr;
  uint64_t offset_ = 0;
};

uint32_t crc32(const void* data, size_t n, uint32_t crc = 0);

}  // namespace mugen
