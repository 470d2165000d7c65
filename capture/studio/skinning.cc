#include "capture/studio/skinning.h"

#include <Eigen/Geometry>
#include <Eigen/LU>

#include "core/error.h"

namespace mugen::studio {
namespace {

Eigen::Vector3f transformNormal(const Eigen::Matrix3d& linear, const Eigen::Vector3f& n) {
  // Inverse transpose keeps normals perpendicular under non-uniform scale; a singular matrix
  // (a joint scaled to zero) falls back to the matrix itself.
  Eigen::Matrix3d m = linear;
  const double det = m.determinant();
  if (std::abs(det) > 1e-30) m = m.inverse().transpose().eval();
  Eigen::Vector3d r = m * n.cast<double>();
  const double len = r.norm();
  if (len > 0) r /= len;
  return r.cast<float>();
}

}  // namespace

void skinLinearBlend(const std::vector<Eigen::Vector3f>& rest_positions,
                     const std::vector<Eigen::Vector3f>& rest_normals, const SkinBinding& binding,
                     const std::vector<Eigen::Matrix4d>& joint_matrices,
                     const Eigen::Matrix4d& out_from_skin, std::vector<Eigen::Vector3f>* positions,
                     std::vector<Eigen::Vector3f>* normals) {
  MUGEN_CHECK(binding.size() == rest_positions.size() && binding.weights.size() == binding.size(),
              "skinning", "binding has " << binding.size() << " vertices, mesh "
                                         << rest_positions.size());
  const bool with_normals = !rest_normals.empty() && normals != nullptr;
  for (size_t v = 0; v < rest_positions.size(); ++v) {
    Eigen::Vector4d w = binding.weights[v].cast<double>().cwiseMax(0.0);
    const double sum = w.sum();
    if (sum > 0) {
      w /= sum;
    } else {
      w = Eigen::Vector4d(1, 0, 0, 0);  // unweighted vertex: follow its first joint
    }
    Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
    for (int k = 0; k < 4; ++k) {
      if (w[k] == 0) continue;
      const uint16_t j = binding.joints[v][k];
      MUGEN_CHECK(j < joint_matrices.size(), "skinning",
                  "vertex " << v << " names joint " << j << " of " << joint_matrices.size());
      m += w[k] * joint_matrices[j];
    }
    m = (out_from_skin * m).eval();
    const Eigen::Vector4d p = m * rest_positions[v].cast<double>().homogeneous();
    positions->push_back(p.head<3>().cast<float>());
    if (with_normals) normals->push_back(transformNormal(m.topLeftCorner<3, 3>(), rest_normals[v]));
  }
}

void transformRigid(const std::vector<Eigen::Vector3f>& rest_positions,
                    const std::vector<Eigen::Vector3f>& rest_normals,
                    const Eigen::Matrix4d& out_from_local, std::vector<Eigen::Vector3f>* positions,
                    std::vector<Eigen::Vector3f>* normals) {
  for (const auto& p : rest_positions)
    positions->push_back((out_from_local * p.cast<double>().homogeneous()).head<3>().cast<float>());
  if (rest_normals.empty() || normals == nullptr) return;
  for (const auto& n : rest_normals)
    normals->push_back(transformNormal(out_from_local.topLeftCorner<3, 3>(), n));
}

}  // namespace mugen::studio
