#include "capture/studio/room.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <functional>

#include "core/error.h"

namespace mugen::studio {

Room roomAroundRig(const Rig& rig, double clearance, double min_half_extent) {
  MUGEN_CHECK(!rig.cameras.empty(), "rig " + rig.name, "has no cameras: no room to build");
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  if (rig.capture_volume) centre = rig.capture_volume->center();
  Eigen::AlignedBox3d box;
  box.extend(Eigen::Vector3d(centre.x() - min_half_extent, centre.y() - min_half_extent, 0));
  box.extend(Eigen::Vector3d(centre.x() + min_half_extent, centre.y() + min_half_extent, 2.4));
  for (const Camera& cam : rig.cameras) {
    const Eigen::Vector3d c = cam.center();
    box.extend(Eigen::Vector3d(c.x() - clearance, c.y() - clearance, 0));
    box.extend(Eigen::Vector3d(c.x() + clearance, c.y() + clearance, c.z() + clearance));
  }
  if (rig.capture_volume) box.extend(rig.capture_volume->max() + Eigen::Vector3d(0, 0, 0.3));
  box.min().z() = 0;
  return Room{box};
}

namespace {

// A grid quad patch: origin + i*du + j*dv for i <= nu, j <= nv; (du x dv) is the facing side.
void addPatch(RoomSurface* s, const Eigen::Vector3d& origin, const Eigen::Vector3d& u_axis,
              const Eigen::Vector3d& v_axis, double cell,
              const std::function<Eigen::Vector2f(const Eigen::Vector3d&)>& uv_of) {
  const int nu = std::max(1, static_cast<int>(std::ceil(u_axis.norm() / cell)));
  const int nv = std::max(1, static_cast<int>(std::ceil(v_axis.norm() / cell)));
  const Eigen::Vector3f normal = u_axis.cross(v_axis).normalized().cast<float>();
  const uint32_t base = static_cast<uint32_t>(s->mesh.positions.size());
  for (int j = 0; j <= nv; ++j)
    for (int i = 0; i <= nu; ++i) {
      const Eigen::Vector3d p = origin + u_axis * (double(i) / nu) + v_axis * (double(j) / nv);
      s->mesh.positions.push_back(p.cast<float>());
      s->mesh.normals.push_back(normal);
      s->mesh.colors.push_back({255, 255, 255});
      s->uvs.push_back(uv_of(p));
    }
  auto at = [&](int i, int j) { return base + static_cast<uint32_t>(j * (nu + 1) + i); };
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      s->mesh.triangles.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      s->mesh.triangles.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
}

}  // namespace

std::vector<RoomSurface> buildRoomSurfaces(const Room& room, double cell) {
  MUGEN_CHECK(cell > 0, "room", "cell size must be positive");
  const Eigen::Vector3d lo = room.box.min(), hi = room.box.max();
  const double sx = hi.x() - lo.x(), sy = hi.y() - lo.y(), h = hi.z() - lo.z();
  MUGEN_CHECK(sx > 0 && sy > 0 && h > 0, "room", "empty box");
  std::vector<RoomSurface> out(kSurfaceCount);
  out[0].kind = Surface::kFloor;
  out[1].kind = Surface::kWalls;
  out[2].kind = Surface::kCeiling;
  const float ft = static_cast<float>(kFloorTextureMetres);
  const float wt = static_cast<float>(kWallTextureMetres);
  addPatch(&out[0], lo, {sx, 0, 0}, {0, sy, 0}, cell, [&](const Eigen::Vector3d& p) {
    return Eigen::Vector2f(float(p.x()) / ft, float(p.y()) / ft);
  });
  // Walls face inwards; u runs along the wall so the texture's skirting stays at the bottom.
  const double zh = h;
  auto wall_uv = [&](double along) {
    return [=](const Eigen::Vector3d& p) {
      return Eigen::Vector2f(float(along == 0 ? p.x() : p.y()) / wt, float((zh - p.z()) / zh));
    };
  };
  addPatch(&out[1], {lo.x(), lo.y(), 0}, {0, 0, h}, {sx, 0, 0}, cell, wall_uv(0));  // y = lo
  addPatch(&out[1], {lo.x(), hi.y(), 0}, {sx, 0, 0}, {0, 0, h}, cell, wall_uv(0));  // y = hi
  addPatch(&out[1], {lo.x(), lo.y(), 0}, {0, sy, 0}, {0, 0, h}, cell, wall_uv(1));  // x = lo
  addPatch(&out[1], {hi.x(), lo.y(), 0}, {0, 0, h}, {0, sy, 0}, cell, wall_uv(1));  // x = hi
  addPatch(&out[2], {lo.x(), lo.y(), hi.z()}, {0, sy, 0}, {sx, 0, 0}, cell,
           [&](const Eigen::Vector3d& p) {
             return Eigen::Vector2f(float(p.x()) / ft, float(p.y()) / ft);
           });
  return out;
}

// ---------------------------------------------------------------------------------------------
// Procedural textures: lattice value noise, periodic so that textures tile without seams.

namespace {

uint32_t hash3(uint32_t x, uint32_t y, uint32_t seed) {
  uint32_t h = x * 0x8da6b343u ^ y * 0xd8163841u ^ seed * 0xcb1ab31fu;
  h ^= h >> 13;
  h *= 0x5bd1e995u;
  h ^= h >> 15;
  return h;
}

double lattice(int x, int y, int period_x, int period_y, uint32_t seed) {
  const int px = ((x % period_x) + period_x) % period_x;
  const int py = ((y % period_y) + period_y) % period_y;
  return (hash3(static_cast<uint32_t>(px), static_cast<uint32_t>(py), seed) & 0xffffff) /
         double(0xffffff);
}

// Smooth value noise in [0,1] at (u, v) in lattice units, periodic with the given periods.
double valueNoise(double u, double v, int period_x, int period_y, uint32_t seed) {
  const int x0 = static_cast<int>(std::floor(u)), y0 = static_cast<int>(std::floor(v));
  const double fx = u - x0, fy = v - y0;
  const double sx = fx * fx * (3 - 2 * fx), sy = fy * fy * (3 - 2 * fy);
  const double a = lattice(x0, y0, period_x, period_y, seed);
  const double b = lattice(x0 + 1, y0, period_x, period_y, seed);
  const double c = lattice(x0, y0 + 1, period_x, period_y, seed);
  const double d = lattice(x0 + 1, y0 + 1, period_x, period_y, seed);
  return (a + (b - a) * sx) * (1 - sy) + (c + (d - c) * sx) * sy;
}

// Fractal sum over octaves; (u, v) in [0,1)^2 of the tile; base frequency in cells per tile.
double fbm(double u, double v, int freq_x, int freq_y, int octaves, uint32_t seed) {
  double sum = 0, amp = 0.5, norm = 0;
  for (int o = 0; o < octaves; ++o) {
    sum += amp * valueNoise(u * freq_x, v * freq_y, freq_x, freq_y, seed + 7919u * o);
    norm += amp;
    amp *= 0.5;
    freq_x *= 2;
    freq_y *= 2;
  }
  return sum / norm;
}

uint8_t toByte(double v) { return static_cast<uint8_t>(std::clamp(v, 0.0, 255.0) + 0.5); }

Image makeImage(int w, int h) {
  Image img;
  img.width = w;
  img.height = h;
  img.format = PixelFormat::kRgb8;
  img.data.resize(static_cast<size_t>(w) * h * 3);
  return img;
}

}  // namespace

Image floorTexture(int size, uint32_t seed) {
  MUGEN_CHECK(size >= 16 && size <= 8192, "floor texture", "size " << size << " out of range");
  Image img = makeImage(size, size);
  // Planks run along u: 10 rows across the tile, each row cut into planks of half a tile,
  // staggered from row to row. Tones vary per plank between honey and walnut, with grain
  // stretched along the plank and dark seams between planks.
  constexpr int kRows = 10;
  tbb::parallel_for(0, size, [&](int y) {
    const double v = (y + 0.5) / size;
    const int row = static_cast<int>(v * kRows);
    const double in_row = v * kRows - row;
    for (int x = 0; x < size; ++x) {
      const double u = (x + 0.5) / size;
      const double shift = (hash3(row, 99, seed) & 0xff) / 255.0;
      const double along = u * 2 + shift;  // two planks per tile length
      const int plank = static_cast<int>(std::floor(along)) % 2;
      const double in_plank = along - std::floor(along);
      const uint32_t id = hash3(row, plank, seed + 1);
      const double tone = (id & 0xff) / 255.0;
      const double grain = fbm(u, v, 4, 160, 3, seed + 2 + (id & 7));  // long thin streaks
      const double figure = fbm(u, v, 8, 8, 4, seed + 3);
      double r = 128 + 62 * tone, g = 86 + 40 * tone, b = 52 + 22 * tone;
      const double k = 0.78 + 0.32 * grain + 0.12 * (figure - 0.5);
      r *= k, g *= k, b *= k;
      const double seam_v = std::min(in_row, 1 - in_row) * size / kRows;  // texels to the seam
      const double seam_u = std::min(in_plank, 1 - in_plank) * size / 2;
      if (seam_v < 1.2 || seam_u < 1.2) r *= 0.45, g *= 0.45, b *= 0.45;
      uint8_t* p = &img.data[(static_cast<size_t>(y) * size + x) * 3];
      p[0] = toByte(r), p[1] = toByte(g), p[2] = toByte(b);
    }
  });
  return img;
}

Image wallTexture(int width, int height, double wall_height_m, uint32_t seed) {
  MUGEN_CHECK(width >= 16 && height >= 16 && wall_height_m > 0.5, "wall texture",
              "size " << width << "x" << height << ", height " << wall_height_m << " m");
  Image img = makeImage(width, height);
  const double skirting_m = 0.12, rail_m = 0.95;
  tbb::parallel_for(0, height, [&](int y) {
    const double v = (y + 0.5) / height;      // 0 at the top
    const double z = (1 - v) * wall_height_m;  // metres above the floor
    for (int x = 0; x < width; ++x) {
      const double u = (x + 0.5) / width;
      // Plaster: pale warm grey with large soft blotches and fine grain.
      const double blotch = fbm(u, v, 3, 3, 4, seed);
      const double fine = fbm(u, v, 64, 64, 2, seed + 1);
      double r = 196, g = 190, b = 174;
      double k = 0.86 + 0.2 * blotch + 0.06 * (fine - 0.5);
      if (z < rail_m) {  // lower panel: a muted teal-grey, as studios paint the dado
        r = 122, g = 138, b = 136;
        k = 0.9 + 0.14 * blotch + 0.08 * (fine - 0.5);
      }
      if (std::abs(z - rail_m) < 0.02) r = 228, g = 224, b = 214, k = 1;  // chair rail
      if (z < skirting_m) {
        r = 74, g = 64, b = 58;
        k = z > skirting_m - 0.012 ? 1.35 : 0.95 + 0.1 * fine;  // lit top edge
      }
      uint8_t* p = &img.data[(static_cast<size_t>(y) * width + x) * 3];
      p[0] = toByte(r * k), p[1] = toByte(g * k), p[2] = toByte(b * k);
    }
  });
  return img;
}

Image ceilingTexture(int size, uint32_t seed) {
  MUGEN_CHECK(size >= 16 && size <= 8192, "ceiling texture", "size " << size << " out of range");
  Image img = makeImage(size, size);
  tbb::parallel_for(0, size, [&](int y) {
    const double v = (y + 0.5) / size;
    for (int x = 0; x < size; ++x) {
      const double u = (x + 0.5) / size;
      // Acoustic tiles: a grid of 0.4 m panels (four per 1.6 m repeat) with speckle.
      const double speckle = fbm(u, v, 96, 96, 2, seed);
      const double gu = std::fmod(u * 4, 1.0), gv = std::fmod(v * 4, 1.0);
      const bool grid = gu < 0.012 || gv < 0.012;
      const double k = grid ? 0.7 : 0.92 + 0.12 * speckle;
      uint8_t* p = &img.data[(static_cast<size_t>(y) * size + x) * 3];
      p[0] = toByte(222 * k), p[1] = toByte(220 * k), p[2] = toByte(214 * k);
    }
  });
  return img;
}

}  // namespace mugen::studio
