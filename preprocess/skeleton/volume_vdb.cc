#include "preprocess/skeleton/volume_vdb.h"

#include <openvdb/io/Stream.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/LevelSetUtil.h>
#include <openvdb/tools/MeshToVolume.h>

#include <cmath>
#include <mutex>
#include <sstream>

#include "core/error.h"

namespace mugen::skeleton {
namespace {

void initVdb() {
  static std::once_flag once;
  std::call_once(once, [] { openvdb::initialize(); });
}

// Copies the active voxels and tiles of `grid` (those passing `inside`) into a dense box.
template <typename GridT, typename Pred>
VoxelVolume denseFromActive(const GridT& grid, Pred inside, const std::string& where) {
  const openvdb::CoordBBox bbox = grid.evalActiveVoxelBoundingBox();
  MUGEN_CHECK(!bbox.empty(), where, "the voxel grid '" << grid.getName() << "' has no inside voxels");
  const openvdb::Coord dim = bbox.dim();
  MUGEN_CHECK(double(dim.x()) * dim.y() * dim.z() < 2.0e9, where,
              "the voxel grid's bounding box " << dim.x() << "x" << dim.y() << "x" << dim.z()
                                              << " is too large to thin");
  const openvdb::Vec3d vs = grid.voxelSize();
  MUGEN_CHECK(std::abs(vs.x() - vs.y()) < 1e-9 * vs.x() && std::abs(vs.x() - vs.z()) < 1e-9 * vs.x() &&
                  grid.transform().isLinear(),
              where, "the voxel grid's transform is not uniform and linear (voxel size "
                         << vs.x() << " " << vs.y() << " " << vs.z() << ")");
  VoxelVolume v(dim.x(), dim.y(), dim.z(), vs.x());
  v.origin_ijk = {bbox.min().x(), bbox.min().y(), bbox.min().z()};
  const openvdb::Vec3d o = grid.indexToWorld(openvdb::Coord(0, 0, 0));
  v.world_origin = Eigen::Vector3d(o.x(), o.y(), o.z());
  for (auto it = grid.cbeginValueOn(); it; ++it) {
    if (!inside(*it)) continue;
    openvdb::CoordBBox b;
    it.getBoundingBox(b);
    for (int k = b.min().z(); k <= b.max().z(); ++k)
      for (int j = b.min().y(); j <= b.max().y(); ++j)
        for (int i = b.min().x(); i <= b.max().x(); ++i)
          v.inside[v.index(i - bbox.min().x(), j - bbox.min().y(), k - bbox.min().z())] = 1;
  }
  return v;
}

template <typename GridT>
VoxelVolume fromScalar(const GridT& grid, const std::string& where) {
  using V = typename GridT::ValueType;
  if (grid.getGridClass() == openvdb::GRID_LEVEL_SET) {
    auto mask = openvdb::tools::sdfInteriorMask(grid, V(0));
    return denseFromActive(*mask, [](bool b) { return b; }, where);
  }
  return denseFromActive(grid, [](V x) { return x > V(0); }, where);
}

}  // namespace

VoxelVolume volumeFromVdbStream(const std::vector<uint8_t>& bytes, const std::string& where) {
  initVdb();
  MUGEN_CHECK(!bytes.empty(), where, "the frame has no voxel grid (empty volume)");
  openvdb::GridPtrVecPtr grids;
  try {
    std::istringstream in(std::string(reinterpret_cast<const char*>(bytes.data()), bytes.size()),
                          std::ios::binary);
    openvdb::io::Stream stream(in);
    grids = stream.getGrids();
  } catch (const std::exception& e) {
    throw Error(where, std::string("not a readable OpenVDB stream (") + std::to_string(bytes.size()) +
                           " bytes): " + e.what());
  }
  MUGEN_CHECK(grids && !grids->empty(), where, "the OpenVDB stream holds no grid");
  const openvdb::GridBase::Ptr base = grids->front();
  // A bool hull's active voxels are its inside, whatever value they hold (OpenVDB's topology
  // operations leave the background value in voxels they activate).
  if (auto g = openvdb::gridPtrCast<openvdb::BoolGrid>(base))
    return denseFromActive(*g, [](bool) { return true; }, where);
  if (auto g = openvdb::gridPtrCast<openvdb::MaskGrid>(base))
    return denseFromActive(*g, [](bool) { return true; }, where);
  if (auto g = openvdb::gridPtrCast<openvdb::FloatGrid>(base)) return fromScalar(*g, where);
  if (auto g = openvdb::gridPtrCast<openvdb::DoubleGrid>(base)) return fromScalar(*g, where);
  throw Error(where, "the OpenVDB grid '" + base->getName() + "' is of type " + base->type() +
                         "; expected a bool, mask, float or double grid");
}

std::vector<uint8_t> vdbStreamFromVolume(const VoxelVolume& v) {
  initVdb();
  v.validate("voxel volume");
  auto grid = openvdb::BoolGrid::create(false);
  grid->setTransform(openvdb::math::Transform::createLinearTransform(v.voxel_size));
  grid->transform().postTranslate(openvdb::Vec3d(v.world_origin.x(), v.world_origin.y(),
                                                 v.world_origin.z()));
  grid->setName("volume");
  auto acc = grid->getAccessor();
  for (int k = 0; k < v.dims[2]; ++k)
    for (int j = 0; j < v.dims[1]; ++j)
      for (int i = 0; i < v.dims[0]; ++i)
        if (v.inside[v.index(i, j, k)])
          acc.setValueOn(openvdb::Coord(v.origin_ijk[0] + i, v.origin_ijk[1] + j, v.origin_ijk[2] + k),
                         true);
  std::ostringstream out(std::ios::binary);
  openvdb::GridPtrVec grids{grid};
  openvdb::io::Stream(out).write(grids);
  const std::string s = out.str();
  return std::vector<uint8_t>(s.begin(), s.end());
}

VoxelVolume voxelizeMesh(const Mesh& mesh, double voxel_size, const std::string& where) {
  initVdb();
  MUGEN_CHECK(!mesh.empty(), where, "the mesh has no triangles");
  MUGEN_CHECK(std::isfinite(voxel_size) && voxel_size > 0, where,
              "voxel size must be positive, got " << voxel_size);
  auto xform = openvdb::math::Transform::createLinearTransform(voxel_size);
  std::vector<openvdb::Vec3s> points;
  points.reserve(mesh.positions.size());
  for (const auto& p : mesh.positions) points.emplace_back(p.x(), p.y(), p.z());
  std::vector<openvdb::Vec3I> tris;
  tris.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles) {
    for (uint32_t idx : t)
      MUGEN_CHECK(idx < mesh.positions.size(), where,
                  "triangle vertex index " << idx << " out of range (" << mesh.positions.size()
                                           << " vertices)");
    tris.emplace_back(t[0], t[1], t[2]);
  }
  // Skinned character meshes are rarely watertight (open seams, separate shells, overlaps), so
  // the level set's sign is not trusted: voxels within 0.75 voxel of the surface are the
  // surface, and everything the outside cannot reach through face steps is inside.
  auto sdf = openvdb::tools::meshToLevelSet<openvdb::FloatGrid>(*xform, points, tris, 2.0f);
  auto band = openvdb::BoolGrid::create(false);
  band->setTransform(xform->copy());
  auto acc = band->getAccessor();
  const float limit = float(0.75 * voxel_size);
  for (auto it = sdf->cbeginValueOn(); it; ++it)
    if (std::abs(*it) <= limit) acc.setValueOn(it.getCoord(), true);
  VoxelVolume v = padded(denseFromActive(*band, [](bool b) { return b; }, where), 1);
  fillCavities(v);
  return v;
}

}  // namespace mugen::skeleton
