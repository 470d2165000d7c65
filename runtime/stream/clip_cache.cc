#include "runtime/stream/clip_cache.h"

#include <filesystem>

#include "core/error.h"

namespace mugen::runtime {

size_t approximateBytes(const ClipFrame& f) {
  const Mesh& m = f.mesh;
  return m.positions.size() * sizeof(Eigen::Vector3f) + m.normals.size() * sizeof(Eigen::Vector3f) +
         m.colors.size() * sizeof(Rgb) + m.triangles.size() * sizeof(Triangle) +
         f.skeleton.pointCount() * sizeof(Eigen::Vector3f) + f.volume.size();
}

ClipCache::ClipCache(const std::string& graph_dir, const MotionGraph& graph, size_t capacity)
    : nclips_(graph.clips.size()), capacity_(std::max<size_t>(capacity, 2)) {
  const std::filesystem::path dir(graph_dir);
  for (const GraphClip& c : graph.clips) {
    const std::string path = (dir / c.file).string();
    MUGEN_CHECK(std::filesystem::exists(path), "graph.json: clip " + c.name,
                "names a missing file " << path);
    readers_.push_back(std::make_unique<ClipReader>(path));
    MUGEN_CHECK(readers_.back()->frameCount() >= c.frames, path,
                "has " << readers_.back()->frameCount() << " frames but graph.json says "
                       << c.frames);
  }
  for (size_t i = 0; i < graph.transitions.size(); ++i) {
    const Transition& t = graph.transitions[i];
    if (t.clip_file.empty() || t.length == 0) {
      transition_reader_.push_back(-1);
      continue;
    }
    const std::string path = (dir / t.clip_file).string();
    MUGEN_CHECK(std::filesystem::exists(path), "graph.json: transition " + std::to_string(i),
                "names a missing file " << path);
    readers_.push_back(std::make_unique<ClipReader>(path));
    MUGEN_CHECK(readers_.back()->frameCount() >= t.length, path,
                "has " << readers_.back()->frameCount() << " frames but the transition needs "
                       << t.length);
    transition_reader_.push_back(static_cast<int>(readers_.size() - 1));
  }
}

std::shared_ptr<const ClipFrame> ClipCache::clipFrame(int clip, uint32_t frame) {
  MUGEN_CHECK(clip >= 0 && static_cast<size_t>(clip) < nclips_, "clip cache",
              "no clip " << clip);
  return get(clip, frame);
}

std::shared_ptr<const ClipFrame> ClipCache::transitionFrame(int transition, uint32_t frame) {
  MUGEN_CHECK(transition >= 0 && static_cast<size_t>(transition) < transition_reader_.size() &&
                  transition_reader_[transition] >= 0,
              "clip cache", "transition " << transition << " has no clip file");
  return get(transition_reader_[transition], frame);
}

std::shared_ptr<const ClipFrame> ClipCache::get(int reader, uint32_t frame) {
  const Key key{reader, frame};
  auto it = map_.find(key);
  if (it != map_.end()) {
    ++hits_;
    lru_.splice(lru_.begin(), lru_, it->second.second);
    return it->second.first;
  }
  ++misses_;
  auto f = std::make_shared<const ClipFrame>(readers_[reader]->read(frame));
  lru_.push_front(key);
  map_[key] = {f, lru_.begin()};
  bytes_ += approximateBytes(*f);
  while (lru_.size() > capacity_) {
    const Key old = lru_.back();
    lru_.pop_back();
    auto victim = map_.find(old);
    bytes_ -= approximateBytes(*victim->second.first);
    map_.erase(victim);
  }
  return f;
}

}  // namespace mugen::runtime
