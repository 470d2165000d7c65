// An actor from a glTF 2.0 asset: its default scene's node hierarchy, posed by one of its
// animations, skinned (linear blend, 4 joints per vertex) or rigidly carried by its node.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "capture/studio/actor.h"
#include "capture/studio/gltf_asset.h"

namespace mugen::studio {

class GltfActor : public Actor {
 public:
  // The reference pose for placement is the rest pose: every node at its stored transform, no
  // animation applied (the skin's bind pose for Mixamo-style assets).
  GltfActor(GltfAsset asset, const ActorPlacement& placement);

  std::vector<MotionInfo> motions() const override;
  PosedActor pose(const std::string& motion, double t_seconds) const override;
  // The rest pose, placed like pose().
  PosedActor restPose() const;

  // The rest pose's bounds in the asset's own units, turned +Z up, before placement.
  const Eigen::AlignedBox3d& referenceBounds() const { return reference_bounds_; }
  const GltfAsset& asset() const { return asset_; }

 private:
  struct LocalPose {
    std::vector<Eigen::Vector3d> translation, scale;
    std::vector<Eigen::Quaterniond> rotation;
    std::vector<std::vector<double>> weights;
  };
  LocalPose restLocal() const;
  void animate(const GltfAnimation& anim, double t, LocalPose* local) const;
  PosedActor build(const LocalPose& local, const Eigen::Matrix4d& out_from_gltf) const;

  GltfAsset asset_;
  std::vector<int> order_;  // scene nodes, parents before children
  struct Instance {
    int node = -1;
    int mesh = -1;
  };
  std::vector<Instance> instances_;
  Mesh template_;  // colours and triangles of all instances, concatenated
  std::vector<Eigen::Vector2f> uvs_;
  std::vector<int> triangle_material_;
  std::vector<ActorMaterial> materials_;
  bool any_missing_normals_ = false;
  std::vector<JointInfo> joints_;
  std::vector<int> joint_nodes_;
  Eigen::AlignedBox3d reference_bounds_;
  Eigen::Matrix4d world_from_gltf_ = Eigen::Matrix4d::Identity();
};

std::unique_ptr<Actor> loadGltfActor(const std::string& path, const ActorPlacement& placement);

}  // namespace mugen::studio
