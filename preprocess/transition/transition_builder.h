// The link command's transition step: for every edge of the motion graph, reads the source and
// target frames from their clips, interpolates the in-between frames (interpolate.h) and writes
// them as a transition clip `transitions/t_NNNN.clip` in the graph folder, with a picture of the
// transition as a strip of frames `transitions/t_NNNN.png`.
#pragma once

#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "core/clip.h"
#include "preprocess/link/graph_build.h"
#include "preprocess/transition/interpolate.h"

namespace mugen::transition {

struct BuilderOptions {
  TransitionOptions interpolation;
  double sample_rate = 4;  // Eq. 6's R, as in linking
  bool strips = true;      // write the PNG strips
};

class TransitionClipBuilder final : public link::TransitionBuilder {
 public:
  TransitionClipBuilder(std::string graph_dir, BuilderOptions options);
  // Builds t.length in-between frames when the link step planned a length (t.length > 0),
  // options.interpolation.frames otherwise.
  void build(const MotionGraph& graph, size_t index, Transition& t) override;
  nlohmann::json report() const;

 private:
  const ClipReader& reader(const MotionGraph& graph, int clip);
  std::string dir_;
  BuilderOptions options_;
  std::map<int, std::unique_ptr<ClipReader>> readers_;
  size_t built_ = 0, frames_ = 0, unfacing_ = 0;
  uint64_t bytes_ = 0;  // transition clip files written
  uint32_t shortest_ = 0, longest_ = 0;
  double seconds_ = 0;
};

// The target frame's mesh brought into the source's coordinates (Transition::sourceFromTarget).
Mesh alignMesh(const Mesh& m, const Eigen::Isometry3d& source_from_target);

// Front (-Y) orthographic thumbnails of the meshes side by side, with labels; PNG bytes.
std::vector<uint8_t> renderStripPng(const std::vector<const Mesh*>& meshes,
                                    const std::vector<std::string>& labels, int tile_w, int tile_h);

}  // namespace mugen::transition
