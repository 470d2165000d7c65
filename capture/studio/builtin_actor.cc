#include "capture/studio/builtin_actor.h"

#include <cmath>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>

#include "capture/studio/animation.h"
#include "capture/studio/builtin_body.h"
#include "capture/studio/builtin_motions.h"
#include "capture/studio/placement.h"
#include "capture/studio/skinning.h"
#include "core/error.h"

namespace mugen::studio {
namespace {

// A varied body and its rest skin, built once per style and kept for the process.
struct Dressed {
  builtin::Body body;
  builtin::RestSkin skin;
};

std::shared_ptr<const Dressed> dressed(const builtin::Style& style) {
  static std::mutex mutex;
  static std::map<std::string, std::shared_ptr<const Dressed>> cache;
  const std::string key = builtin::styleJson(style).dump();
  std::lock_guard<std::mutex> lock(mutex);
  auto& slot = cache[key];
  if (!slot) {
    auto d = std::make_shared<Dressed>();
    d->body = builtin::makeBody(style);
    d->skin = builtin::buildRestSkin(d->body);
    slot = std::move(d);
  }
  return slot;
}

class BuiltinActor : public Actor {
 public:
  BuiltinActor(const ActorPlacement& placement, const builtin::Style& style)
      : dressed_(style.seed == 0 && builtin::styleJson(style) == builtin::styleJson({}) ? nullptr
                                                                                        : dressed(style)),
        body_(dressed_ ? dressed_->body : builtin::body()),
        skin_(dressed_ ? dressed_->skin : builtin::restSkin()) {
    Eigen::AlignedBox3d bounds;
    for (const auto& v : skin_.mesh.positions) bounds.extend(v.cast<double>());
    world_from_actor_ = worldFromActor(placement, bounds, "builtin actor");
  }

  std::vector<MotionInfo> motions() const override {
    std::vector<MotionInfo> out;
    for (const auto& m : builtin::motions()) out.push_back({m.name, m.duration_s});
    return out;
  }

  PosedActor pose(const std::string& motion, double t) const override {
    const builtin::Motion* found = nullptr;
    for (const auto& m : builtin::motions())
      if (m.name == motion) found = &m;
    if (found == nullptr) {
      std::string known;
      for (const auto& m : builtin::motions()) known += (known.empty() ? "" : ", ") + m.name;
      throw Error("builtin actor", "unknown motion '" + motion + "'; known motions: " + known);
    }
    MUGEN_CHECK(std::isfinite(t), "builtin actor", "motion time must be finite, got " << t);
    return posed(found->at(loopTime(t, found->duration_s), body_));
  }

 private:
  PosedActor posed(const builtin::Pose& pose) const {
    const builtin::Body& body = body_;
    // Rest orientations are the identity, so a joint's global rotation is its parent's times
    // its own, and it sits where its rest offset from the parent, turned, puts it.
    std::vector<Eigen::Matrix3d> rot(builtin::kJointCount);
    std::vector<Eigen::Vector3d> pos(builtin::kJointCount);
    std::vector<Eigen::Matrix4d> skinning(builtin::kJointCount, Eigen::Matrix4d::Identity());
    for (int j = 0; j < builtin::kJointCount; ++j) {
      const int parent = body.joints[j].parent;
      const Eigen::Matrix3d local = pose.rotation[j].normalized().toRotationMatrix();
      if (parent < 0) {
        rot[j] = local;
        pos[j] = body.rest[j] + pose.root_offset;
      } else {
        rot[j] = rot[parent] * local;
        pos[j] = pos[parent] + rot[parent] * (body.rest[j] - body.rest[parent]);
      }
      // joint world matrix x inverse bind matrix (the bind matrix is a pure translation).
      skinning[j].topLeftCorner<3, 3>() = rot[j];
      skinning[j].topRightCorner<3, 1>() = pos[j] - rot[j] * body.rest[j];
    }
    PosedActor out;
    out.mesh.triangles = skin_.mesh.triangles;
    out.mesh.colors = skin_.mesh.colors;
    out.mesh.positions.reserve(skin_.mesh.positions.size());
    out.mesh.normals.reserve(skin_.mesh.normals.size());
    skinLinearBlend(skin_.mesh.positions, skin_.mesh.normals, skin_.binding, skinning,
                    world_from_actor_, &out.mesh.positions, &out.mesh.normals);
    out.joints = body.joints;
    for (const auto& p : pos) out.joint_positions.push_back((world_from_actor_ * p.homogeneous()).head<3>());
    return out;
  }

  std::shared_ptr<const Dressed> dressed_;  // null for the demo actor (body() and restSkin())
  const builtin::Body& body_;
  const builtin::RestSkin& skin_;
  Eigen::Matrix4d world_from_actor_;
};

}  // namespace

std::unique_ptr<Actor> makeBuiltinActor(const ActorPlacement& placement, const builtin::Style& style) {
  return std::make_unique<BuiltinActor>(placement, style);
}

}  // namespace mugen::studio
