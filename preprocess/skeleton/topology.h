// Local topology of a voxel in a 26-connected object with a 6-connected background, computed on
// its 3x3x3 neighbourhood given as a 26-bit mask (bit n set: neighbour n is inside). Neighbour n
// is offset kNeighbourOffsets[n]. A voxel is simple (removing it changes no component, cavity
// or tunnel) iff T26 = 1 and T6 = 1 (Bertrand and Malandain 1994): exactly one 26-component of
// the object among its 26 neighbours, and exactly one 6-component of the background among its
// 18 neighbours that touches one of its 6 face neighbours.
#pragma once

#include <array>
#include <cstdint>

namespace mugen::skeleton {

extern const std::array<std::array<int, 3>, 26> kNeighbourOffsets;

int topologicalNumber26(uint32_t inside_mask);
int topologicalNumber6(uint32_t inside_mask);
bool isSimple(uint32_t inside_mask);
// Bit n set for the 6 face neighbours.
uint32_t faceNeighbourMask();

}  // namespace mugen::skeleton
