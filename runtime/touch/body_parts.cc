#include "runtime/touch/body_parts.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <limits>

namespace mugen::runtime::touch {

namespace {

double segmentDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

}  // namespace

std::vector<std::string> bodyPartNames(const Skeleton& s, const Eigen::Vector3d& facing) {
  std::vector<std::string> names(s.parts.size());
  std::vector<int> limbs;  // unlabelled endpoint parts
  for (size_t i = 0; i < s.parts.size(); ++i) {
    const SkeletonPart& p = s.parts[i];
    if (!p.label.empty()) {
      names[i] = p.label;
      continue;
    }
    const bool ends_free = p.end_node >= 0 && p.end_node < static_cast<int>(s.nodes.size()) &&
                           s.nodes[p.end_node].kind != SkeletonNode::Kind::kJunction && !p.points.empty();
    if (ends_free) limbs.push_back(static_cast<int>(i));
    else names[i] = "torso";
  }
  auto tip = [&](int i) { return s.parts[i].points.back().cast<double>(); };
  std::sort(limbs.begin(), limbs.end(), [&](int a, int b) { return tip(a).z() > tip(b).z(); });
  const Eigen::Vector3d right = facing.cross(Eigen::Vector3d::UnitZ());
  auto side = [&](int a, int b, const std::string& kind) {
    // a and b are a pair; the one further along `right` is the right one.
    const bool a_right = tip(a).dot(right) >= tip(b).dot(right);
    names[a] = (a_right ? "right_" : "left_") + kind;
    names[b] = (a_right ? "left_" : "right_") + kind;
  };
  const size_t n = limbs.size();
  if (n >= 1) names[limbs[0]] = "head";
  if (n >= 3) side(limbs[n - 1], limbs[n - 2], "leg");
  else if (n == 2) names[limbs[1]] = "leg";
  if (n >= 5) side(limbs[1], limbs[2], "arm");
  else if (n == 4) names[limbs[1]] = "arm";
  for (size_t k = 3; k + 2 < n; ++k) names[limbs[k]] = "limb" + std::to_string(k);
  return names;
}

int nearestPart(const Skeleton& s, const Eigen::Vector3d& p, double* distance) {
  int best = -1;
  double bd = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < s.parts.size(); ++i) {
    const auto& pts = s.parts[i].points;
    for (size_t k = 0; k < pts.size(); ++k) {
      const Eigen::Vector3d a = pts[k].cast<double>();
      const Eigen::Vector3d b = pts[k + 1 < pts.size() ? k + 1 : k].cast<double>();
      const double d = segmentDistance(p, a, b);
      if (d < bd) {
        bd = d;
        best = static_cast<int>(i);
      }
    }
  }
  if (distance) *distance = bd;
  return best;
}

}  // namespace mugen::runtime::touch
