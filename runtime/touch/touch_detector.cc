#include "runtime/touch/touch_detector.h"

#include "runtime/touch/body_parts.h"

namespace mugen::runtime::touch {

std::optional<TouchEvent> TouchDetector::update(const Eigen::Vector3d& tip_world,
                                                const std::shared_ptr<const ClipFrame>& frame,
                                                const Eigen::Isometry3d& world_from_content) {
  if (!frame) return std::nullopt;
  if (frame != frame_) {
    frame_ = frame;
    query_ = std::make_unique<SurfaceQuery>(frame->mesh);
    ++builds_;
  }
  const Eigen::Vector3d tip_content = world_from_content.inverse() * tip_world;
  last_distance_ = query_->distance(tip_content);
  if (!touching_ && last_distance_ < config_.radius_m) {
    touching_ = true;
    TouchEvent e;
    e.distance_m = last_distance_;
    e.tip_world = tip_world;
    const int p = nearestPart(frame->skeleton, tip_content);
    if (p >= 0) e.part = bodyPartNames(frame->skeleton, config_.facing)[p];
    else e.part = "body";  // a frame without a skeleton: still a touch
    return e;
  }
  if (touching_ && last_distance_ > config_.release_radius_m) {
    touching_ = false;
    TouchEvent e;
    e.kind = TouchEvent::Kind::kEnd;
    e.distance_m = last_distance_;
    e.tip_world = tip_world;
    return e;
  }
  return std::nullopt;
}

}  // namespace mugen::runtime::touch
