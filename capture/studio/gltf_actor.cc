#include "capture/studio/gltf_actor.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "capture/studio/placement.h"
#include "capture/studio/skinning.h"
#include "core/error.h"

namespace mugen::studio {

GltfActor::GltfActor(GltfAsset asset, const ActorPlacement& placement) : asset_(std::move(asset)) {
  const int count = static_cast<int>(asset_.nodes.size());
  // Depth-first from the scene roots; nodes outside the scene are neither drawn nor jointed.
  std::vector<char> seen(count, 0);
  std::vector<int> stack(asset_.scene_roots.rbegin(), asset_.scene_roots.rend());
  while (!stack.empty()) {
    const int n = stack.back();
    stack.pop_back();
    if (seen[n]) continue;
    seen[n] = 1;
    order_.push_back(n);
    const auto& ch = asset_.nodes[n].children;
    for (auto it = ch.rbegin(); it != ch.rend(); ++it) stack.push_back(*it);
  }
  // Joints may hang outside the default scene in odd files: pose them too.
  for (const GltfSkin& s : asset_.skins)
    for (int j : s.joints)
      if (!seen[j]) {
        std::vector<int> chain;
        for (int p = j; p >= 0 && !seen[p]; p = asset_.nodes[p].parent) chain.push_back(p);
        for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
          seen[*it] = 1;
          order_.push_back(*it);
        }
      }

  for (int n : order_) {
    const GltfNode& node = asset_.nodes[n];
    if (node.mesh < 0 || seen[n] != 1 || asset_.meshes[node.mesh].primitives.empty()) continue;
    bool in_scene = false;
    for (int p = n; p >= 0; p = asset_.nodes[p].parent)
      if (std::find(asset_.scene_roots.begin(), asset_.scene_roots.end(), p) != asset_.scene_roots.end())
        in_scene = true;
    if (in_scene) instances_.push_back({n, node.mesh});
  }
  MUGEN_CHECK(!instances_.empty(), asset_.path, "the default scene has no triangle meshes");

  bool textured = false;
  for (const GltfMaterial& m : asset_.materials) {
    ActorMaterial am;
    am.texture = m.texture;
    am.base_color = m.base_color;
    textured |= !m.texture.empty();
    materials_.push_back(std::move(am));
  }
  const int default_material = static_cast<int>(materials_.size());
  bool needs_default = false;
  for (const Instance& inst : instances_) {
    for (const GltfPrimitive& p : asset_.meshes[inst.mesh].primitives) {
      const uint32_t base = static_cast<uint32_t>(template_.colors.size());
      template_.colors.insert(template_.colors.end(), p.colors.begin(), p.colors.end());
      for (const Triangle& t : p.triangles) {
        template_.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
        triangle_material_.push_back(p.material >= 0 ? p.material : default_material);
      }
      needs_default |= p.material < 0;
      if (textured) {
        if (p.uvs.empty()) uvs_.insert(uvs_.end(), p.positions.size(), Eigen::Vector2f::Zero());
        else uvs_.insert(uvs_.end(), p.uvs.begin(), p.uvs.end());
      }
      any_missing_normals_ |= p.normals.empty();
    }
  }
  if (needs_default) materials_.push_back(ActorMaterial{Image{}, Rgb{255, 255, 255}});

  // Joints: the skins' joints (a node may serve several skins), each parented to its nearest
  // jointed ancestor. An asset without skins reports its scene nodes instead.
  std::vector<int> index_of(count, -1);
  for (const GltfSkin& s : asset_.skins)
    for (int j : s.joints)
      if (index_of[j] < 0) {
        index_of[j] = static_cast<int>(joint_nodes_.size());
        joint_nodes_.push_back(j);
      }
  if (joint_nodes_.empty())
    for (int n : order_) {
      index_of[n] = static_cast<int>(joint_nodes_.size());
      joint_nodes_.push_back(n);
    }
  for (int n : joint_nodes_) {
    JointInfo ji;
    ji.name = asset_.nodes[n].name;
    for (int p = asset_.nodes[n].parent; p >= 0; p = asset_.nodes[p].parent)
      if (index_of[p] >= 0) {
        ji.parent = index_of[p];
        break;
      }
    joints_.push_back(ji);
  }

  const PosedActor rest = build(restLocal(), zupFromYup());
  for (const auto& v : rest.mesh.positions) reference_bounds_.extend(v.cast<double>());
  world_from_gltf_ = worldFromActor(placement, reference_bounds_, asset_.path) * zupFromYup();
}

std::vector<MotionInfo> GltfActor::motions() const {
  std::vector<MotionInfo> out;
  for (const GltfAnimation& a : asset_.animations) out.push_back({a.name, a.duration});
  return out;
}

GltfActor::LocalPose GltfActor::restLocal() const {
  LocalPose l;
  for (const GltfNode& n : asset_.nodes) {
    l.translation.push_back(n.translation);
    l.rotation.push_back(n.rotation);
    l.scale.push_back(n.scale);
    l.weights.push_back(n.weights);
  }
  return l;
}

void GltfActor::animate(const GltfAnimation& anim, double t, LocalPose* l) const {
  for (const GltfChannel& ch : anim.channels) {
    if (asset_.nodes[ch.node].has_matrix) continue;  // glTF forbids animating matrix nodes
    switch (ch.path) {
      case GltfChannel::Path::kTranslation: {
        const auto v = sampleTrack(ch.track, t);
        l->translation[ch.node] = {v[0], v[1], v[2]};
        break;
      }
      case GltfChannel::Path::kScale: {
        const auto v = sampleTrack(ch.track, t);
        l->scale[ch.node] = {v[0], v[1], v[2]};
        break;
      }
      case GltfChannel::Path::kRotation:
        l->rotation[ch.node] = sampleRotation(ch.track, t);
        break;
      case GltfChannel::Path::kWeights:
        l->weights[ch.node] = sampleTrack(ch.track, t);
        break;
    }
  }
}

PosedActor GltfActor::build(const LocalPose& l, const Eigen::Matrix4d& out_from_gltf) const {
  const size_t count = asset_.nodes.size();
  std::vector<Eigen::Matrix4d> global(count, Eigen::Matrix4d::Identity());
  for (int n : order_) {
    const GltfNode& node = asset_.nodes[n];
    const Eigen::Matrix4d local =
        node.has_matrix ? node.matrix : composeTrs(l.translation[n], l.rotation[n], l.scale[n]);
    global[n] = node.parent >= 0 ? Eigen::Matrix4d(global[node.parent] * local) : local;
  }

  PosedActor out;
  out.mesh.colors = template_.colors;
  out.mesh.triangles = template_.triangles;
  out.mesh.positions.reserve(template_.colors.size());
  out.mesh.normals.reserve(any_missing_normals_ ? 0 : template_.colors.size());
  std::vector<Eigen::Vector3f> morphed_p, morphed_n;
  for (const Instance& inst : instances_) {
    const GltfNode& node = asset_.nodes[inst.node];
    std::vector<Eigen::Matrix4d> joint_matrices;
    if (node.skin >= 0) {
      const GltfSkin& skin = asset_.skins[node.skin];
      for (size_t j = 0; j < skin.joints.size(); ++j)
        joint_matrices.push_back(global[skin.joints[j]] * skin.inverse_bind[j]);
    }
    const std::vector<double>& weights = l.weights[inst.node];
    for (const GltfPrimitive& p : asset_.meshes[inst.mesh].primitives) {
      const std::vector<Eigen::Vector3f>* pos = &p.positions;
      const std::vector<Eigen::Vector3f>* nrm = &p.normals;
      bool morph = false;
      for (size_t k = 0; k < p.targets.size() && k < weights.size(); ++k) morph |= weights[k] != 0;
      if (morph) {
        morphed_p = p.positions;
        morphed_n = p.normals;
        for (size_t k = 0; k < p.targets.size() && k < weights.size(); ++k) {
          const float w = static_cast<float>(weights[k]);
          if (w == 0) continue;
          for (size_t v = 0; v < p.targets[k].positions.size(); ++v) morphed_p[v] += w * p.targets[k].positions[v];
          for (size_t v = 0; v < p.targets[k].normals.size(); ++v) morphed_n[v] += w * p.targets[k].normals[v];
        }
        pos = &morphed_p;
        nrm = &morphed_n;
      }
      std::vector<Eigen::Vector3f>* normals_out = any_missing_normals_ ? nullptr : &out.mesh.normals;
      // glTF: a skinned mesh's own node transform is ignored; joints carry it all.
      if (node.skin >= 0 && p.skin.size() > 0) {
        skinLinearBlend(*pos, *nrm, p.skin, joint_matrices, out_from_gltf, &out.mesh.positions,
                        normals_out);
      } else {
        transformRigid(*pos, *nrm, out_from_gltf * global[inst.node], &out.mesh.positions,
                       normals_out);
      }
    }
  }
  if (any_missing_normals_) out.mesh.computeNormals();
  out.uvs = uvs_;
  out.triangle_material = triangle_material_;
  out.materials = materials_;
  out.joints = joints_;
  for (int n : joint_nodes_)
    out.joint_positions.push_back((out_from_gltf * global[n].col(3)).head<3>());
  return out;
}

PosedActor GltfActor::restPose() const { return build(restLocal(), world_from_gltf_); }

PosedActor GltfActor::pose(const std::string& motion, double t) const {
  const GltfAnimation* anim = nullptr;
  for (const GltfAnimation& a : asset_.animations)
    if (a.name == motion) {
      anim = &a;
      break;
    }
  if (anim == nullptr) {
    std::string known;
    for (const GltfAnimation& a : asset_.animations) known += (known.empty() ? "" : ", ") + a.name;
    throw Error(asset_.path, "unknown motion '" + motion + "'; known motions: " +
                                 (known.empty() ? std::string("none (the asset has no animations)") : known));
  }
  MUGEN_CHECK(std::isfinite(t), asset_.path, "motion time must be finite, got " << t);
  LocalPose local = restLocal();
  // Keys need not start at 0: a loop runs over [0, duration) and holds the first key before it.
  animate(*anim, loopTime(t, anim->duration), &local);
  return build(local, world_from_gltf_);
}

std::unique_ptr<Actor> loadGltfActor(const std::string& path, const ActorPlacement& placement) {
  return std::make_unique<GltfActor>(readGltf(path), placement);
}

}  // namespace mugen::studio
