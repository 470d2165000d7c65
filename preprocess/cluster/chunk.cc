#include "preprocess/cluster/chunk.h"

#include <algorithm>
#include <filesystem>
#include <sstream>

#include "core/clip.h"
#include "core/error.h"
#include "core/fileio.h"
#include "core/report.h"

namespace fs = std::filesystem;

namespace mugen::cluster {
namespace {

std::string range(uint32_t a, uint32_t b) { return std::to_string(a) + ":" + std::to_string(b); }

// The first key path where two configs differ ("carve.min_views"), or "" when equal.
std::string firstDifference(const nlohmann::json& a, const nlohmann::json& b, const std::string& at = "") {
  if (a.is_object() && b.is_object()) {
    for (const auto& [k, v] : a.items()) {
      const std::string key = at.empty() ? k : at + "." + k;
      if (!b.contains(k)) return key;
      const std::string d = firstDifference(v, b[k], key);
      if (!d.empty()) return d;
    }
    for (const auto& [k, v] : b.items())
      if (!a.contains(k)) return at.empty() ? k : at + "." + k;
    return "";
  }
  return a == b ? "" : (at.empty() ? "(whole config)" : at);
}

}  // namespace

nlohmann::json ChunkManifest::toJson() const {
  return {{"take", take},         {"name", name},
          {"take_frames", take_frames}, {"first_frame", first_frame},
          {"end_frame", end_frame},   {"frames_written", frames_written},
          {"skipped", skipped},       {"voxel_size", voxel_size},
          {"config", config}};
}

ChunkManifest ChunkManifest::fromJson(const nlohmann::json& j, const std::string& where) {
  ChunkManifest m;
  try {
    m.take = j.at("take").get<std::string>();
    m.name = j.at("name").get<std::string>();
    m.take_frames = j.at("take_frames").get<uint32_t>();
    m.first_frame = j.at("first_frame").get<uint32_t>();
    m.end_frame = j.at("end_frame").get<uint32_t>();
    m.frames_written = j.at("frames_written").get<uint32_t>();
    m.skipped = j.at("skipped").get<std::vector<uint32_t>>();
    m.voxel_size = j.at("voxel_size").get<double>();
    m.config = j.at("config");
  } catch (const nlohmann::json::exception& e) {
    throw Error(where, std::string("not a chunk manifest: ") + e.what());
  }
  MUGEN_CHECK(m.first_frame < m.end_frame && m.end_frame <= m.take_frames, where,
              "frame range " << range(m.first_frame, m.end_frame) << " outside the take's "
                             << m.take_frames << " frames");
  MUGEN_CHECK(m.frames_written + m.skipped.size() == m.end_frame - m.first_frame, where,
              m.frames_written << " frames written and " << m.skipped.size() << " skipped do not make the range "
                               << range(m.first_frame, m.end_frame));
  return m;
}

std::string manifestPath(const std::string& chunk_clip) { return chunk_clip + ".chunk.json"; }

ChunkManifest manifestFromReport(const nlohmann::json& report, const std::string& take_dir,
                                 uint32_t take_frames, uint32_t first, uint32_t end) {
  ChunkManifest m;
  m.take = fs::absolute(take_dir).lexically_normal().string();
  if (!m.take.empty() && m.take.back() == '/') m.take.pop_back();
  m.name = fs::path(take_dir).filename().string();
  if (m.name.empty()) m.name = fs::path(m.take).filename().string();
  m.take_frames = take_frames;
  m.first_frame = first;
  m.end_frame = end;
  m.frames_written = report.at("frames_written").get<uint32_t>();
  for (const auto& s : report.at("skipped")) m.skipped.push_back(s.at("frame").get<uint32_t>());
  m.voxel_size = report.at("voxel_size").get<double>();
  m.config = report.at("config");
  return m;
}

void writeManifest(const std::string& chunk_clip, const ChunkManifest& m) {
  writeJsonAtomic(manifestPath(chunk_clip), m.toJson());
}

ChunkManifest readChunk(const std::string& chunk_clip) {
  MUGEN_CHECK(fs::is_regular_file(chunk_clip), chunk_clip, "no such chunk clip");
  const std::string mp = manifestPath(chunk_clip);
  MUGEN_CHECK(fs::is_regular_file(mp), chunk_clip,
              "no chunk manifest " << mp << " beside it: the chunk is incomplete, or was not written by "
                                      "`reconstruct --chunk`");
  const ChunkManifest m = ChunkManifest::fromJson(readJsonFile(mp), mp);
  const ClipReader clip(chunk_clip);
  MUGEN_CHECK(clip.frameCount() == m.frames_written, chunk_clip,
              "the clip holds " << clip.frameCount() << " frames, its manifest says " << m.frames_written);
  MUGEN_CHECK(clip.info().name == m.name, chunk_clip,
              "the clip is named '" << clip.info().name << "', its manifest says '" << m.name << "'");
  return m;
}

bool chunkDone(const std::string& chunk_clip) {
  try {
    readChunk(chunk_clip);
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

nlohmann::json mergeChunks(const std::vector<std::string>& chunk_clips, const std::string& out) {
  Stopwatch sw;
  MUGEN_CHECK(!chunk_clips.empty(), "merge", "no chunk clips given");
  struct Chunk {
    std::string path;
    ChunkManifest m;
  };
  std::vector<Chunk> chunks;
  for (const std::string& p : chunk_clips) chunks.push_back({p, readChunk(p)});
  std::stable_sort(chunks.begin(), chunks.end(),
                   [](const Chunk& a, const Chunk& b) { return a.m.first_frame < b.m.first_frame; });

  // Every chunk must come from the first's take, config and voxel size.
  const Chunk& ref = chunks.front();
  for (const Chunk& c : chunks) {
    MUGEN_CHECK(c.m.take == ref.m.take && c.m.name == ref.m.name && c.m.take_frames == ref.m.take_frames,
                c.path, "is a chunk of take " << c.m.take << " (" << c.m.take_frames << " frames), but " << ref.path
                                              << " is of take " << ref.m.take << " (" << ref.m.take_frames
                                              << " frames)");
    MUGEN_CHECK(c.m.voxel_size == ref.m.voxel_size, c.path,
                "reconstructed at voxel size " << c.m.voxel_size << " m, but " << ref.path << " at "
                                               << ref.m.voxel_size << " m");
    const std::string d = firstDifference(c.m.config, ref.m.config);
    MUGEN_CHECK(d.empty(), c.path,
                "reconstructed with another config than " << ref.path << " (they differ at " << d << ")");
  }
  // Ranges: no overlap, no gap, the whole take.
  MUGEN_CHECK(ref.m.first_frame == 0, ref.path,
              "gap: frames " << range(0, ref.m.first_frame) << " of take " << ref.m.name
                             << " are in no chunk (the first chunk starts at frame " << ref.m.first_frame << ")");
  for (size_t i = 1; i < chunks.size(); ++i) {
    const Chunk &a = chunks[i - 1], &b = chunks[i];
    MUGEN_CHECK(b.m.first_frame >= a.m.end_frame, b.path,
                "overlap: its frames " << range(b.m.first_frame, b.m.end_frame) << " overlap chunk " << a.path
                                       << " (" << range(a.m.first_frame, a.m.end_frame) << ")");
    MUGEN_CHECK(b.m.first_frame == a.m.end_frame, b.path,
                "gap: frames " << range(a.m.end_frame, b.m.first_frame) << " of take " << ref.m.name
                               << " are in no chunk (between " << a.path << " and this one)");
  }
  const Chunk& last = chunks.back();
  MUGEN_CHECK(last.m.end_frame == last.m.take_frames, last.path,
              "gap: frames " << range(last.m.end_frame, last.m.take_frames) << " of take " << ref.m.name
                             << " are in no chunk (the last chunk ends at frame " << last.m.end_frame << ")");

  // Copy the frames in take order; the writer renames the clip into place only when complete.
  const ClipReader first(ref.path);
  ClipWriter writer(out, ref.m.name, first.info().fps);
  nlohmann::json jchunks = nlohmann::json::array(), skipped = nlohmann::json::array();
  for (const Chunk& c : chunks) {
    const ClipReader r(c.path);
    MUGEN_CHECK(r.info().fps == first.info().fps, c.path,
                "recorded at " << r.info().fps << " fps, " << ref.path << " at " << first.info().fps);
    for (uint32_t f = 0; f < r.frameCount(); ++f) writer.append(r.read(f, true));
    for (uint32_t s : c.m.skipped) skipped.push_back(s);
    jchunks.push_back({{"chunk", c.path}, {"frames", range(c.m.first_frame, c.m.end_frame)},
                       {"frames_written", c.m.frames_written}});
  }
  MUGEN_CHECK(writer.framesWritten() > 0, out, "the chunks hold no frames (all were skipped)");
  writer.finish();
  return {{"command", "merge"},     {"take", ref.m.take},
          {"name", ref.m.name},     {"out", out},
          {"chunks", jchunks},      {"frames_written", writer.framesWritten()},
          {"frames_skipped", skipped.size()}, {"skipped", skipped},
          {"voxel_size", ref.m.voxel_size},   {"total_s", sw.seconds()}};
}

}  // namespace mugen::cluster
