// Touch with hysteresis: a touch begins when the tip comes within radius of the surface and
// ends only when it is beyond release radius again, so a tip hovering at the boundary does not
// chatter. The touched part is the skeleton part nearest the tip.
#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <optional>
#include <string>

#include "core/clip.h"
#include "runtime/input/input_config.h"
#include "runtime/touch/surface_query.h"

namespace mugen::runtime::touch {

struct TouchEvent {
  enum class Kind { kBegin, kEnd } kind = Kind::kBegin;
  std::string part;        // body part name (begin)
  double distance_m = 0;   // tip to surface
  Eigen::Vector3d tip_world = Eigen::Vector3d::Zero();
};

class TouchDetector {
 public:
  explicit TouchDetector(const input::TouchConfig& config) : config_(config) {}

  // `frame` is the displayed content frame, placed by world_from_content. Rebuilds the surface
  // query only when the frame changes.
  std::optional<TouchEvent> update(const Eigen::Vector3d& tip_world,
                                   const std::shared_ptr<const ClipFrame>& frame,
                                   const Eigen::Isometry3d& world_from_content);
  bool touching() const { return touching_; }
  double lastDistance() const { return last_distance_; }
  uint64_t surfaceBuilds() const { return builds_; }

 private:
  input::TouchConfig config_;
  std::shared_ptr<const ClipFrame> frame_;
  std::unique_ptr<SurfaceQuery> query_;
  bool touching_ = false;
  double last_distance_ = 0;
  uint64_t builds_ = 0;
};

}  // namespace mugen::runtime::touch
