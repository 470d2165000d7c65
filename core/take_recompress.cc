#include "core/take_recompress.h"

#include <fcntl.h>
#include <stdio.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/fileio.h"
#include "core/take.h"

namespace fs = std::filesystem;

namespace mugen {

namespace {

uint64_t frameBytes(const fs::path& take) {
  uint64_t n = 0;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(take / "frames", ec))
    if (e.path().extension() == ".frames") n += fs::file_size(e.path(), ec);
  return n;
}

// Everything of the take but its frames and take.json goes along: hard links where the file
// system allows (no copy of ground truth or plates), copies otherwise.
void linkOtherFiles(const fs::path& from, const fs::path& to) {
  for (auto it = fs::recursive_directory_iterator(from); it != fs::recursive_directory_iterator(); ++it) {
    const fs::path rel = fs::relative(it->path(), from);
    if (rel == "frames" || rel == "take.json") {
      if (it->is_directory()) it.disable_recursion_pending();
      continue;
    }
    const fs::path dst = to / rel;
    std::error_code ec;
    if (it->is_directory()) {
      fs::create_directories(dst, ec);
      if (ec) throw Error(dst.string(), "cannot create: " + ec.message());
      continue;
    }
    fs::remove(dst, ec);  // rig.json and plates the writer made: the original's bytes win
    fs::create_hard_link(it->path(), dst, ec);
    if (ec) {
      ec.clear();
      fs::copy_file(it->path(), dst, fs::copy_options::overwrite_existing, ec);
      if (ec) throw Error(dst.string(), "cannot copy from " + it->path().string() + ": " + ec.message());
    }
  }
}

void writeFrames(const TakeReader& old, TakeWriter& writer, const std::function<void(size_t, size_t)>& progress) {
  const uint32_t n = old.frameCount();
  for (uint32_t s = 0; s < n; ++s) {
    writer.writeSet(s, old.timestamp(s), old.readSet(s));
    if (progress) progress(s + 1, 2 * size_t{n});
  }
  for (size_t c = 0; c < old.cameraCount(); ++c) writer.countDropped(c, old.info().cameras[c].dropped);
}

void checkFrames(const TakeReader& old, const TakeReader& fresh, RecompressResult* r,
                 const std::function<void(size_t, size_t)>& progress) {
  const uint32_t n = old.frameCount();
  MUGEN_CHECK(fresh.frameCount() == n, fresh.dir(),
              "rewritten take has " << fresh.frameCount() << " frame sets, the original " << n);
  for (uint32_t s = 0; s < n; ++s) {
    for (size_t c = 0; c < old.cameraCount(); ++c) {
      const auto a = old.readImage(s, c);
      const auto b = fresh.readImage(s, c);
      const std::string where = fresh.dir() + ", camera " + old.info().cameras[c].name + ", frame " + std::to_string(s);
      MUGEN_CHECK(a.has_value() == b.has_value(), where, "the rewritten frame is " << (b ? "present" : "missing")
                                                                                << ", the original not");
      if (!a) continue;
      MUGEN_CHECK(a->data == b->data && a->width == b->width && a->height == b->height && a->format == b->format,
                  where, "the rewritten frame differs from the original");
      ++r->frames;
      r->raw_payload_bytes += a->data.size();
    }
    if (progress) progress(n + s + 1, 2 * size_t{n});
  }
}

}  // namespace

RecompressResult recompressTake(const std::string& dir, const FrameEncoding& encoding,
                                const std::function<void(size_t, size_t)>& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  RecompressResult r;
  const fs::path take = fs::absolute(dir).lexically_normal();
  const TakeReader old(take.string());
  const fs::path tmp = take.parent_path() / (take.filename().string() + ".recompress-" + std::to_string(::getpid()));
  std::error_code ec;
  fs::remove_all(tmp, ec);
  try {
    {
      TakeWriterOptions opt;
      opt.encoding = encoding;
      TakeWriter writer(tmp.string(), old.rig(), old.info(), opt);
      writeFrames(old, writer, progress);
      writer.finish(old.info().status == "aborted" ? "aborted" : "complete", old.info().error);
    }
    // The writer recounts frames, sets and raw fallbacks; status, error and the creation time
    // stay the original's.
    nlohmann::json j = readJsonFile((tmp / "take.json").string());
    j["status"] = old.info().status;
    j["error"] = old.info().error;
    j["created"] = old.info().created;
    writeJsonAtomic((tmp / "take.json").string(), j);
    linkOtherFiles(take, tmp);
    {
      const TakeReader fresh(tmp.string());
      checkFrames(old, fresh, &r, progress);
    }
    r.frame_sets = old.frameCount();
    r.bytes_before = frameBytes(take);
    r.bytes_after = frameBytes(tmp);
    if (::renameat2(AT_FDCWD, tmp.c_str(), AT_FDCWD, take.c_str(), RENAME_EXCHANGE) != 0)
      throw Error(take.string(), std::string("cannot swap in the rewritten take: ") + std::strerror(errno));
  } catch (...) {
    fs::remove_all(tmp, ec);
    throw;
  }
  fs::remove_all(tmp, ec);  // the original, now under the temporary name
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace mugen
