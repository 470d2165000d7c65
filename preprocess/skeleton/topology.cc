#include "preprocess/skeleton/topology.h"

#include <bit>
#include <cstdlib>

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

struct Tables {
  uint32_t adj26[26];  // neighbours 26-adjacent to neighbour n (within the 26)
  uint32_t adj6[26];   // neighbours 6-adjacent to neighbour n
  uint32_t n18 = 0;    // the 18 face and edge neighbours
  uint32_t n6 = 0;     // the 6 face neighbours
  Tables() {
    const auto o = makeOffsets();
    for (int a = 0; a < 26; ++a) {
      adj26[a] = adj6[a] = 0;
      const int l1 = std::abs(o[a][0]) + std::abs(o[a][1]) + std::abs(o[a][2]);
      if (l1 <= 2) n18 |= 1u << a;
      if (l1 == 1) n6 |= 1u << a;
      for (int b = 0; b < 26; ++b) {
        if (a == b) continue;
        const int dx = std::abs(o[a][0] - o[b][0]), dy = std::abs(o[a][1] - o[b][1]),
                  dz = std::abs(o[a][2] - o[b][2]);
        if (dx <= 1 && dy <= 1 && dz <= 1) adj26[a] |= 1u << b;
        if (dx + dy + dz == 1) adj6[a] |= 1u << b;
      }
    }
  }
};

const Tables& tables() {
  static const Tables t;
  return t;
}

// Components of `set` (through `adj`) that contain a bit of `seeds`; stops counting at 2.
int components(uint32_t set, const uint32_t* adj, uint32_t seeds) {
  int n = 0;
  while (set & seeds) {
    uint32_t comp = (set & seeds) & (~(set & seeds) + 1);  // lowest seed
    uint32_t frontier = comp;
    while (frontier) {
      uint32_t grow = 0;
      for (uint32_t f = frontier; f; f &= f - 1) grow |= adj[std::countr_zero(f)];
      grow &= set & ~comp;
      comp |= grow;
      frontier = grow;
    }
    set &= ~comp;
    if (++n > 1) return n;
  }
  return n;
}

}  // namespace

const std::array<std::array<int, 3>, 26> kNeighbourOffsets = makeOffsets();

int topologicalNumber26(uint32_t inside) {
  const Tables& t = tables();
  const uint32_t all = (1u << 26) - 1;
  return components(inside & all, t.adj26, all);
}

int topologicalNumber6(uint32_t inside) {
  const Tables& t = tables();
  const uint32_t background = ~inside & t.n18;
  return components(background, t.adj6, t.n6);
}

bool isSimple(uint32_t inside) {
  // Cheap rejections first: an interior voxel (all six faces inside) is never simple.
  const Tables& t = tables();
  if ((inside & t.n6) == t.n6) return false;
  return topologicalNumber6(inside) == 1 && topologicalNumber26(inside) == 1;
}

uint32_t faceNeighbourMask() { return tables().n6; }

}  // namespace mugen::skeleton
