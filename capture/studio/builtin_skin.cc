// Meshing the built-in humanoid's rest pose: its signed distance sampled into an OpenVDB level
// set, meshed by volumeToMesh, coloured by body region and bound to the skeleton.
#include <openvdb/openvdb.h>
#include <openvdb/tools/SignedFloodFill.h>
#include <openvdb/tools/VolumeToMesh.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>

#include "capture/studio/builtin_body.h"
#include "core/error.h"

namespace mugen::studio::builtin {
namespace {

constexpr double kVoxel = 0.01;       // metres; the wrist (6.4 cm across) spans six voxels
constexpr int kBand = 3;              // narrow band half-width, voxels
constexpr double kWeightEps = 0.02;   // metres; softens the weights at a shape's own surface
constexpr double kWeightCutoff = 0.07;  // metres; bones farther than this have no influence

Mesh meshLevelSet(const Body& b) {
  Eigen::AlignedBox3d box;
  for (const Shape& s : b.shapes) {
    const Eigen::Vector3d r = s.kind == Shape::Kind::kEllipsoid
                                  ? s.b
                                  : Eigen::Vector3d::Constant(std::max(s.ra, s.rb) * std::max(1.0, s.squash));
    const Eigen::Vector3d c0 = s.kind == Shape::Kind::kEllipsoid ? s.a : s.a.cwiseMin(s.b);
    const Eigen::Vector3d c1 = s.kind == Shape::Kind::kEllipsoid ? s.a : s.a.cwiseMax(s.b);
    box.extend(c0 - r);
    box.extend(c1 + r);
  }
  const Eigen::Vector3i lo = (box.min() / kVoxel).array().floor().cast<int>() - (kBand + 2);
  const Eigen::Vector3i hi = (box.max() / kVoxel).array().ceil().cast<int>() + (kBand + 2);
  const Eigen::Vector3i dim = hi - lo + Eigen::Vector3i::Ones();
  std::vector<float> dense(static_cast<size_t>(dim.prod()));
  tbb::parallel_for(tbb::blocked_range<int>(0, dim.z()), [&](const tbb::blocked_range<int>& r) {
    for (int k = r.begin(); k < r.end(); ++k)
      for (int j = 0; j < dim.y(); ++j)
        for (int i = 0; i < dim.x(); ++i) {
          const Eigen::Vector3d p = (lo + Eigen::Vector3i(i, j, k)).cast<double>() * kVoxel;
          dense[(static_cast<size_t>(k) * dim.y() + j) * dim.x() + i] =
              static_cast<float>(bodyDistance(b, p));
        }
  });

  openvdb::initialize();
  const float background = static_cast<float>(kBand * kVoxel);
  openvdb::FloatGrid::Ptr grid = openvdb::FloatGrid::create(background);
  grid->setTransform(openvdb::math::Transform::createLinearTransform(kVoxel));
  grid->setGridClass(openvdb::GRID_LEVEL_SET);
  auto acc = grid->getAccessor();
  for (int k = 0; k < dim.z(); ++k)
    for (int j = 0; j < dim.y(); ++j)
      for (int i = 0; i < dim.x(); ++i) {
        const float d = dense[(static_cast<size_t>(k) * dim.y() + j) * dim.x() + i];
        if (std::abs(d) < background)
          acc.setValue(openvdb::Coord(lo.x() + i, lo.y() + j, lo.z() + k), d);
      }
  openvdb::tools::signedFloodFill(grid->tree());

  std::vector<openvdb::Vec3s> points;
  std::vector<openvdb::Vec3I> tris;
  std::vector<openvdb::Vec4I> quads;
  openvdb::tools::volumeToMesh(*grid, points, tris, quads, 0.0, 0.0);

  Mesh m;
  m.positions.reserve(points.size());
  for (const auto& p : points) m.positions.emplace_back(p.x(), p.y(), p.z());
  // volumeToMesh winds its polygons clockwise seen from outside: split and reverse.
  for (const auto& q : quads) {
    m.triangles.push_back({q[0], q[2], q[1]});
    m.triangles.push_back({q[0], q[3], q[2]});
  }
  for (const auto& t : tris) m.triangles.push_back({t[0], t[2], t[1]});
  std::erase_if(m.triangles, [](const Triangle& t) { return t[0] == t[1] || t[1] == t[2] || t[0] == t[2]; });

  // Drop points no polygon uses so every vertex is on the surface.
  std::vector<int64_t> remap(m.positions.size(), -1);
  std::vector<Eigen::Vector3f> used;
  for (Triangle& t : m.triangles)
    for (uint32_t& v : t) {
      if (remap[v] < 0) {
        remap[v] = static_cast<int64_t>(used.size());
        used.push_back(m.positions[v]);
      }
      v = static_cast<uint32_t>(remap[v]);
    }
  m.positions = std::move(used);

  double volume = 0;
  for (const Triangle& t : m.triangles)
    volume += m.positions[t[0]].cast<double>().dot(
                  m.positions[t[1]].cast<double>().cross(m.positions[t[2]].cast<double>())) / 6;
  MUGEN_CHECK(volume > 0.03 && volume < 0.3, "builtin actor",
              "meshing the body gave volume " << volume << " m^3 (expected about 0.07, outward)");
  return m;
}

}  // namespace

RestSkin buildRestSkin(const Body& b) {
  RestSkin out;
  out.mesh = meshLevelSet(b);
  Mesh& m = out.mesh;
  const size_t n = m.positions.size();
  m.normals.resize(n);
  m.colors.resize(n);
  out.binding.joints.resize(n);
  out.binding.weights.resize(n);
  const double cut = 1 / std::pow(kWeightCutoff + kWeightEps, 3);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t v = r.begin(); v < r.end(); ++v) {
      const Eigen::Vector3d p = m.positions[v].cast<double>();
      // Normals from the distance field's gradient: smoother than the polygons'.
      const double h = kVoxel * 0.5;
      Eigen::Vector3d g;
      for (int a = 0; a < 3; ++a) {
        Eigen::Vector3d e = Eigen::Vector3d::Zero();
        e[a] = h;
        g[a] = bodyDistance(b, p + e) - bodyDistance(b, p - e);
      }
      m.normals[v] = g.normalized().cast<float>();

      std::array<double, kJointCount> joint_d;
      joint_d.fill(1e9);
      double nearest = 1e9;
      Region region = Region::kSkin;
      for (const Shape& s : b.shapes) {
        const double d = shapeDistance(s, p);
        if (d < nearest) {
          nearest = d;
          region = s.region;
        }
        joint_d[s.joint] = std::min(joint_d[s.joint], std::max(d, 0.0));
      }
      // Hair covers the top and back of the head (the face looks along -Y).
      if (region == Region::kSkin && p.z() > b.hair_low && (p.z() > b.hair_high || p.y() > b.hair_back))
        region = Region::kHair;
      m.colors[v] = b.palette[static_cast<int>(region)];

      std::array<std::pair<double, int>, kJointCount> w;
      for (int j = 0; j < kJointCount; ++j)
        w[j] = {std::max(0.0, 1 / std::pow(joint_d[j] + kWeightEps, 3) - cut), j};
      std::partial_sort(w.begin(), w.begin() + 4, w.end(), std::greater<>());
      double sum = w[0].first + w[1].first + w[2].first + w[3].first;
      for (int k = 0; k < 4; ++k) {
        out.binding.joints[v][k] = static_cast<uint16_t>(w[k].second);
        out.binding.weights[v][k] = static_cast<float>(sum > 0 ? w[k].first / sum : (k == 0));
      }
    }
  });
  return out;
}

const RestSkin& restSkin() {
  static const RestSkin skin = buildRestSkin(body());
  return skin;
}

}  // namespace mugen::studio::builtin
