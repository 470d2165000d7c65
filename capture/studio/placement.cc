#include "capture/studio/placement.h"

#include <cmath>

#include "core/error.h"

namespace mugen::studio {

Eigen::Matrix4d zupFromYup() {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  return m;
}

Eigen::Matrix4d worldFromActor(const ActorPlacement& p, const Eigen::AlignedBox3d& ref,
                               const std::string& actor) {
  MUGEN_CHECK(std::isfinite(p.height_m) && p.height_m >= 0, actor,
              "height must be a positive number of metres (or 0 to keep the actor's own), got "
                  << p.height_m);
  MUGEN_CHECK(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.yaw_deg), actor,
              "placement x, y and yaw must be finite");
  MUGEN_CHECK(!ref.isEmpty() && ref.min().allFinite() && ref.max().allFinite(), actor, "the reference pose has no vertices");
  const double height = ref.sizes().z();
  double scale = 1;
  if (p.height_m > 0) {
    MUGEN_CHECK(height > 1e-9, actor,
                "the reference pose has no height (" << height << "), cannot scale it");
    scale = p.height_m / height;
  }
  const Eigen::Vector3d centre(ref.center().x(), ref.center().y(), ref.min().z());
  Eigen::Affine3d t = Eigen::Translation3d(p.x, p.y, 0) *
                      Eigen::AngleAxisd(p.yaw_deg * M_PI / 180, Eigen::Vector3d::UnitZ()) *
                      Eigen::Scaling(scale) * Eigen::Translation3d(-centre);
  return t.matrix();
}

void transformPosed(const Eigen::Matrix4d& m, PosedActor* posed) {
  const Eigen::Matrix3d rot = m.topLeftCorner<3, 3>() / std::cbrt(m.topLeftCorner<3, 3>().determinant());
  for (auto& v : posed->mesh.positions) v = (m * v.cast<double>().homogeneous()).head<3>().cast<float>();
  for (auto& n : posed->mesh.normals) n = (rot * n.cast<double>()).normalized().cast<float>();
  for (auto& j : posed->joint_positions) j = (m * j.homogeneous()).head<3>();
}

}  // namespace mugen::studio
