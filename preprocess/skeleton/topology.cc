#include "preprocess/skeleton/topology.h"


namespace mugen::skeleton {
namespace {

constexpr std::array<std::array<int, 3>, 26> makeOffsets() {
  std::array<std::array<int, 3>, 26> o{};
  int n = 0;
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx)
        if (dx || dy || dz) o[n++] = {dx, dy, dz};
  return o;
}

// The 3x3x3 cube as 27 bits, bit x + 3y + 9z (x, y, z in 0..2; the centre is bit 13). Our 26-bit
// neighbour masks enumerate the same order with the centre left out.
constexpr uint32_t to27(uint32_t m26) { return (m26 & 0x1FFFu) | ((m26 >> 13) << 14); }

constexpr uint32_t planeMask(int axis, int value) {
  uint32_t m = 0;
  for (int z = 0; z < 3; ++z)
    for (int y = 0; y < 3; ++y)
      for (int x = 0; x < 3; ++x)
        if ((axis == 0 ? x : axis == 1 ? y : z) == value) m |= 1u << (x + 3 * y + 9 * z);
  return m;
}
constexpr uint32_t kX0 = planeMask(0, 0), kX2 = planeMask(0, 2);
constexpr uint32_t kY0 = planeMask(1, 0), kY2 = planeMask(1, 2);
constexpr uint32_t kZ0 = planeMask(2, 0), kZ2 = planeMask(2, 2);

// One step of growth inside the cube by a shift along each axis (bits that would wrap dropped).
inline uint32_t stepX(uint32_t s) { return ((s & ~kX2) << 1) | ((s & ~kX0) >> 1); }
inline uint32_t stepY(uint32_t s) { return ((s & ~kY2) << 3) | ((s & ~kY0) >> 3); }
inline uint32_t stepZ(uint32_t s) { return ((s & ~kZ2) << 9) | ((s & ~kZ0) >> 9); }
inline uint32_t grow26(uint32_t s) {
  s |= stepX(s);
  s |= stepY(s);
  return s | stepZ(s);
}
inline uint32_t grow6(uint32_t s) { return s | stepX(s) | stepY(s) | stepZ(s); }

// Components of `set` (27-bit) under the growth `grow`, counting only those that contain a bit of
// `seeds`; stops at 2.
template <uint32_t (*Grow)(uint32_t)>
int components27(uint32_t set, uint32_t seeds) {
  int n = 0;
  while (set & seeds) {
    const uint32_t s = set & seeds;
    uint32_t comp = s & (~s + 1);
    while (true) {
      const uint32_t next = Grow(comp) & set;
      if (next == comp) break;
      comp = next;
    }
    set &= ~comp;
    if (++n > 1) return n;
  }
  return n;
}

constexpr uint32_t kCentre = 1u << 13;
constexpr uint32_t kAll27 = (1u << 27) - 1;
constexpr uint32_t kFace27 = (1u << 4) | (1u << 10) | (1u << 12) | (1u << 14) | (1u << 16) | (1u << 22);
constexpr uint32_t kCorners27 = (1u << 0) | (1u << 2) | (1u << 6) | (1u << 8) | (1u << 18) |
                                (1u << 20) | (1u << 24) | (1u << 26);
constexpr uint32_t kN18_27 = kAll27 & ~kCorners27 & ~kCentre;

}  // namespace

const std::array<std::array<int, 3>, 26> kNeighbourOffsets = makeOffsets();

int topologicalNumber26(uint32_t inside) {
  const uint32_t set = to27(inside) & ~kCentre;
  return components27<grow26>(set, set);
}

int topologicalNumber6(uint32_t inside) {
  // The centre itself is not background, so growth never passes through it.
  const uint32_t background = ~to27(inside) & kN18_27;
  return components27<grow6>(background, kFace27);
}

bool isSimple(uint32_t inside) {
  // Cheap rejection first: an interior voxel (all six faces inside) is never simple.
  const uint32_t m = to27(inside);
  if ((m & kFace27) == kFace27) return false;
  return topologicalNumber6(inside) == 1 && topologicalNumber26(inside) == 1;
}

uint32_t faceNeighbourMask() { return (kFace27 & 0x1FFFu) | ((kFace27 >> 14) << 13); }

}  // namespace mugen::skeleton
