// The virtual studio's room: a box around the rig (floor, four walls, ceiling) tessellated finely
// enough that lens distortion applied per vertex keeps straight-looking edges curved correctly,
// with procedural textures (a plank floor, plaster walls with a skirting board, a plain ceiling).
#pragma once

#include <Eigen/Geometry>
#include <vector>

#include "core/image.h"
#include "core/mesh.h"
#include "core/rig.h"

namespace mugen::studio {

struct Room {
  Eigen::AlignedBox3d box;  // floor at box.min().z() == 0
};

// A box enclosing every camera with `clearance` metres to spare horizontally and above: the
// cameras hang on the walls of the room they see. At least `min_half_extent` from the capture
// volume's centre (or the origin) to each wall.
Room roomAroundRig(const Rig& rig, double clearance = 0.35, double min_half_extent = 1.5);

enum class Surface { kFloor = 0, kWalls = 1, kCeiling = 2 };
constexpr int kSurfaceCount = 3;

// One surface kind: triangles facing into the room, uvs in texture repeats, normals inward.
struct RoomSurface {
  Surface kind;
  Mesh mesh;
  std::vector<Eigen::Vector2f> uvs;
};

// Cells no larger than `cell` metres on a side.
std::vector<RoomSurface> buildRoomSurfaces(const Room& room, double cell = 0.1);

// Procedural textures (deterministic for a seed). The floor texture repeats every
// kFloorTextureMetres; the wall texture spans kWallTextureMetres horizontally and the whole
// wall height vertically (the skirting board is at its bottom).
constexpr double kFloorTextureMetres = 1.6;
constexpr double kWallTextureMetres = 2.0;
Image floorTexture(int size, uint32_t seed);
Image wallTexture(int width, int height, double wall_height_m, uint32_t seed);
Image ceilingTexture(int size, uint32_t seed);

}  // namespace mugen::studio
