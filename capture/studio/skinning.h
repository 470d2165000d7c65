// Linear blend skinning: each vertex follows up to four joints, v' = sum_k w_k J_k v, where J_k
// is the joint's current world matrix times its inverse bind matrix (glTF 2.0, "Skins").
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

namespace mugen::studio {

struct SkinBinding {
  std::vector<std::array<uint16_t, 4>> joints;  // per vertex, indices into the joint matrices
  std::vector<Eigen::Vector4f> weights;         // per vertex; renormalised when not summing to 1

  size_t size() const { return joints.size(); }
};

// Positions and (when rest_normals is not empty) normals skinned by `joint_matrices`, then mapped
// by `out_from_skin` (the actor's placement). Normals use the inverse transpose of each vertex's
// blended matrix and come out unit length. Appends to *positions / *normals.
void skinLinearBlend(const std::vector<Eigen::Vector3f>& rest_positions,
                     const std::vector<Eigen::Vector3f>& rest_normals, const SkinBinding& binding,
                     const std::vector<Eigen::Matrix4d>& joint_matrices,
                     const Eigen::Matrix4d& out_from_skin, std::vector<Eigen::Vector3f>* positions,
                     std::vector<Eigen::Vector3f>* normals);

// The same for a rigid part: every vertex mapped by `out_from_local`.
void transformRigid(const std::vector<Eigen::Vector3f>& rest_positions,
                    const std::vector<Eigen::Vector3f>& rest_normals,
                    const Eigen::Matrix4d& out_from_local, std::vector<Eigen::Vector3f>* positions,
                    std::vector<Eigen::Vector3f>* normals);

}  // namespace mugen::studio
