// Clip streaming for the runtime: every clip and transition clip of a graph is opened once
// (header and index only) and frames are decoded on demand into a bounded least-recently-used
// cache, so memory stays flat however long the performance runs. A frame that fails to read
// (checksum, truncation) throws mugen::Error naming the file and frame; the caller takes that
// clip out of the graph.
#pragma once

#include <cstdint>
#include <list>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/clip.h"
#include "core/graph.h"

namespace mugen::runtime {

class ClipCache {
 public:
  // Opens every clip (graph.clips[i].file) and transition clip (transitions[i].clip_file)
  // relative to `graph_dir`. Throws mugen::Error naming the first file that cannot be opened.
  ClipCache(const std::string& graph_dir, const MotionGraph& graph, size_t capacity_frames);

  // Frames are shared: the renderer keeps one while it draws it even if it is evicted.
  std::shared_ptr<const ClipFrame> clipFrame(int clip, uint32_t frame);
  std::shared_ptr<const ClipFrame> transitionFrame(int transition, uint32_t frame);

  size_t capacity() const { return capacity_; }
  size_t size() const { return lru_.size(); }
  uint64_t hits() const { return hits_; }
  uint64_t misses() const { return misses_; }
  size_t bytesCached() const { return bytes_; }

 private:
  using Key = std::pair<int, uint32_t>;  // reader index, frame
  std::shared_ptr<const ClipFrame> get(int reader, uint32_t frame);

  std::vector<std::unique_ptr<ClipReader>> readers_;  // clips, then transitions
  std::vector<int> transition_reader_;                // -1: no clip file (a cut)
  size_t nclips_ = 0;
  size_t capacity_;
  std::list<Key> lru_;  // front: most recent
  std::map<Key, std::pair<std::shared_ptr<const ClipFrame>, std::list<Key>::iterator>> map_;
  uint64_t hits_ = 0, misses_ = 0;
  size_t bytes_ = 0;
};

size_t approximateBytes(const ClipFrame& f);

}  // namespace mugen::runtime
