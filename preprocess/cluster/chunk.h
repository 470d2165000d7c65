// Chunks: a take reconstructed in pieces (a frame range each, `reconstruct --frames A:B --chunk`)
// and joined again into one clip. Each chunk clip X.clip has a manifest X.clip.chunk.json beside
// it, written after the clip is complete: a chunk without its manifest is not done. The merged
// clip holds the chunks' frames in take order, the same frames a local `reconstruct` writes.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace mugen::cluster {

struct ChunkManifest {
  std::string take;  // the take folder, absolute
  std::string name;  // the clip's name (the take folder's name)
  uint32_t take_frames = 0;
  uint32_t first_frame = 0, end_frame = 0;  // the range reconstructed, end exclusive
  uint32_t frames_written = 0;
  std::vector<uint32_t> skipped;  // frames left out (config on_error "skip")
  double voxel_size = 0;
  nlohmann::json config;  // the reconstruction config as used (ReconstructConfig::toJson)

  nlohmann::json toJson() const;
  static ChunkManifest fromJson(const nlohmann::json& j, const std::string& where);
};

std::string manifestPath(const std::string& chunk_clip);

// From reconstruct's report; written atomically beside the clip.
ChunkManifest manifestFromReport(const nlohmann::json& report, const std::string& take_dir,
                                 uint32_t take_frames, uint32_t first, uint32_t end);
void writeManifest(const std::string& chunk_clip, const ChunkManifest& m);

// Reads the manifest and checks it against the clip (frame count, name). Throws mugen::Error
// naming the chunk when the manifest is missing, unreadable or disagrees with the clip.
ChunkManifest readChunk(const std::string& chunk_clip);

// True when the chunk is complete and agrees with its manifest; no throw.
bool chunkDone(const std::string& chunk_clip);

// Joins the chunks of one take (any order) into `out`. Refuses, naming the chunk: chunks of
// different takes, another config or voxel size, overlapping ranges, gaps, and chunks that do
// not cover the whole take. Returns the report.
nlohmann::json mergeChunks(const std::vector<std::string>& chunk_clips, const std::string& out);

}  // namespace mugen::cluster
