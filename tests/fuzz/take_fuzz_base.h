// The take harnesses: a small valid take (2 cameras, 3 sets, written by TakeWriter) kept in
// memory; each input replaces one of its files, and the take is then opened, recovered or read
// set by set.
#pragma once

#include <filesystem>
#include <map>

#include "core/fileio.h"
#include "core/take.h"
#include "tests/fuzz/fuzz_support.h"
#include "tests/support/cameras.h"

namespace mugen::fuzz {

inline Rig smallRig() {
  Rig rig;
  rig.name = "fuzz";
  for (const char* name : {"cam0", "cam1"}) {
    rig.cameras.push_back(test::pinholeCamera(name, 8, 6, 10, 10, 4, 3));
  }
  return rig;
}

// Writes the small take into `dir` (which must not exist).
inline void writeSmallTake(const std::string& dir, bool finish = true) {
  const Rig rig = smallRig();
  TakeInfo info;
  info.source = "fuzz";
  const PixelFormat formats[2] = {PixelFormat::kMono8, PixelFormat::kRgb8};
  for (int i = 0; i < 2; ++i) {
    TakeCamera c;
    c.name = rig.cameras[i].name;
    c.width = 8;
    c.height = 6;
    c.format = formats[i];
    info.cameras.push_back(c);
  }
  TakeWriter w(dir, rig, info);
  for (uint32_t s = 0; s < 3; ++s) {
    std::vector<std::optional<Image>> set;
    for (int i = 0; i < 2; ++i) {
      Image img;
      img.width = 8;
      img.height = 6;
      img.format = formats[i];
      img.data.resize(img.expectedSize());
      for (size_t k = 0; k < img.data.size(); ++k) img.data[k] = static_cast<uint8_t>(k * 7 + s * 13 + i);
      if (!(s == 1 && i == 1)) set.push_back(img);
      else set.push_back(std::nullopt);
    }
    w.writeSet(s, s / 30.0, set);
  }
  if (finish) w.finish();
}

// The small take's files, relative path -> bytes.
inline const std::map<std::string, std::string>& baseTake() {
  static const std::map<std::string, std::string> files = [] {
    const std::string dir = path("base-take");
    std::filesystem::remove_all(dir);
    writeSmallTake(dir);
    std::map<std::string, std::string> out;
    for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
      if (e.is_regular_file())
        out[std::filesystem::relative(e.path(), dir).string()] = readFileText(e.path().string());
    std::filesystem::remove_all(dir);
    return out;
  }();
  return files;
}

// Lays the take out again in workDir()/take with `replaced` (a relative path) holding the input;
// an empty `dropped` names a file left out. Returns the take's folder.
inline std::string layTake(const std::string& replaced, const uint8_t* data, size_t size,
                           const std::string& dropped = "") {
  const std::string dir = path("take");
  std::filesystem::remove_all(dir);
  for (const auto& [rel, bytes] : baseTake()) {
    if (rel == dropped) continue;
    std::filesystem::create_directories(std::filesystem::path(dir + "/" + rel).parent_path());
    if (rel == replaced) writeFileAtomic(dir + "/" + rel, std::string_view(reinterpret_cast<const char*>(data), size));
    else writeFileAtomic(dir + "/" + rel, bytes);
  }
  return dir;
}

// Opens the take and reads every set (at most 16) and background.
inline void readTake(const std::string& dir) {
  const TakeReader r(dir);
  for (uint32_t s = 0; s < std::min<uint32_t>(r.frameCount(), 16); ++s) {
    try {
      (void)r.readSet(s);
    } catch (const Error& e) {
      checkRefusal(e);  // one bad set; the others must still read
    }
  }
  for (size_t c = 0; c < r.cameraCount() && c < 8; ++c) (void)r.background(c);
}

}  // namespace mugen::fuzz
