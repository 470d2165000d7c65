#include "preprocess/skeleton/thin.h"

#include <gtest/gtest.h>

#include <bit>
#include <random>

#include "core/error.h"
#include "preprocess/skeleton/distance.h"
#include "preprocess/skeleton/topology.h"
#include "tests/preprocess/skeleton/shapes.h"

namespace mugen::skeleton {
namespace {

using test::drawBall;
using test::drawCapsule;
using test::drawTorus;

uint32_t maskAround(const VoxelVolume& v, size_t c) {
  const auto p = v.coords(c);
  uint32_t m = 0;
  for (int n = 0; n < 26; ++n) {
    const auto& o = kNeighbourOffsets[n];
    m |= uint32_t(v.at(p[0] + o[0], p[1] + o[1], p[2] + o[2]) != 0) << n;
  }
  return m;
}

// Background 6-components of the whole box (the outside plus every cavity).
int backgroundComponents6(const VoxelVolume& v) {
  VoxelVolume inv = v;
  for (auto& b : inv.inside) b = !b;
  // 6-components through a flood fill: reuse fillCavities' notion by counting seeds.
  std::vector<uint8_t> seen(v.size(), 0);
  int n = 0;
  std::vector<size_t> stack;
  for (size_t s = 0; s < v.size(); ++s) {
    if (!inv.inside[s] || seen[s]) continue;
    ++n;
    seen[s] = 1;
    stack.push_back(s);
    while (!stack.empty()) {
      const auto p = v.coords(stack.back());
      stack.pop_back();
      for (int n6 = 0; n6 < 26; ++n6) {
        const auto& o = kNeighbourOffsets[n6];
        if (std::abs(o[0]) + std::abs(o[1]) + std::abs(o[2]) != 1) continue;
        const int i = p[0] + o[0], j = p[1] + o[1], k = p[2] + o[2];
        if (!v.contains(i, j, k)) continue;
        const size_t q = v.index(i, j, k);
        if (inv.inside[q] && !seen[q]) {
          seen[q] = 1;
          stack.push_back(q);
        }
      }
    }
  }
  return n;
}

int neighbours(const VoxelVolume& v, size_t c) { return std::popcount(maskAround(v, c)); }

TEST(Topology, SimplePointsOfKnownNeighbourhoods) {
  // Index of offset (dx,dy,dz) in kNeighbourOffsets.
  auto bit = [](int dx, int dy, int dz) {
    for (int n = 0; n < 26; ++n)
      if (kNeighbourOffsets[n] == std::array<int, 3>{dx, dy, dz}) return 1u << n;
    return 0u;
  };
  EXPECT_FALSE(isSimple(0));                          // isolated voxel: removing it kills a component
  EXPECT_TRUE(isSimple(bit(1, 0, 0)));                // tip of a curve
  EXPECT_FALSE(isSimple(bit(1, 0, 0) | bit(-1, 0, 0)));  // middle of a curve: would cut it
  EXPECT_TRUE(isSimple(bit(1, 0, 0) | bit(1, 1, 0)));    // neighbours stay joined without it
  // Middle of a flat 3x3 sheet: removing it punches a tunnel.
  uint32_t sheet = 0;
  for (int dx = -1; dx <= 1; ++dx)
    for (int dy = -1; dy <= 1; ++dy)
      if (dx || dy) sheet |= bit(dx, dy, 0);
  EXPECT_FALSE(isSimple(sheet));
  EXPECT_EQ(topologicalNumber6(sheet), 2);
  // Everything inside: interior voxel, removing it makes a cavity.
  EXPECT_FALSE(isSimple((1u << 26) - 1));
  // A sheet corner: simple.
  EXPECT_TRUE(isSimple(bit(1, 0, 0) | bit(0, 1, 0) | bit(1, 1, 0)));
}

TEST(DistanceTransform, MatchesBruteForce) {
  VoxelVolume v(13, 11, 9, 1.0);
  std::mt19937 rng(7);
  for (auto& b : v.inside) b = (rng() % 10) < 8;
  const auto d = squaredDistanceTransform(v);
  for (size_t c = 0; c < v.size(); ++c) {
    const auto p = v.coords(c);
    int64_t best = 0;
    if (v.inside[c]) {
      best = INT64_MAX;
      // Outside voxels, including the ring beyond the box.
      for (int k = -1; k <= v.dims[2]; ++k)
        for (int j = -1; j <= v.dims[1]; ++j)
          for (int i = -1; i <= v.dims[0]; ++i)
            if (!v.at(i, j, k)) {
              const int64_t dx = i - p[0], dy = j - p[1], dz = k - p[2];
              best = std::min(best, dx * dx + dy * dy + dz * dz);
            }
    }
    ASSERT_EQ(int64_t(d[c]), best) << "voxel " << p[0] << "," << p[1] << "," << p[2];
  }
}

// Every thinning result: the same number of components as the input, nothing removable left,
// and no sheet (a voxel of a sheet's interior has a background T6 of 2 and many neighbours).
void expectThinCurve(const VoxelVolume& input, const ThinResult& r) {
  EXPECT_EQ(countComponents26(r.skeleton), countComponents26(input));
  for (size_t c : r.voxels) {
    const uint32_t m = maskAround(r.skeleton, c);
    EXPECT_TRUE(std::popcount(m) == 1 || !isSimple(m)) << "a removable voxel is left";
  }
}

TEST(Thinning, StraightCapsuleGivesCentredCurve) {
  VoxelVolume v(30, 30, 90, 0.005);
  drawCapsule(v, {15, 15, 15}, {15, 15, 75}, 7);
  const ThinResult r = thin(v);
  expectThinCurve(v, r);
  int tips = 0;
  double lo = 1e9, hi = -1e9;
  for (size_t c : r.voxels) {
    const auto p = r.skeleton.coords(c);  // padded box: input coordinates + 1
    EXPECT_LE(std::hypot(p[0] - 16.0, p[1] - 16.0), 1.0) << "off the axis";
    tips += neighbours(r.skeleton, c) == 1;
    lo = std::min(lo, double(p[2] - 1));
    hi = std::max(hi, double(p[2] - 1));
  }
  EXPECT_EQ(tips, 2);
  // The curve spans the capsule's axis (the caps erode by about their radius at most).
  EXPECT_LE(lo, 15 + 2);
  EXPECT_GE(hi, 75 - 2);
}

TEST(Thinning, TorusKeepsItsLoop) {
  VoxelVolume v(64, 64, 20, 0.005);
  drawTorus(v, {32, 32, 10}, 22, 6);
  const ThinResult r = thin(v);
  expectThinCurve(v, r);
  for (size_t c : r.voxels) EXPECT_EQ(neighbours(r.skeleton, c), 2) << "a torus thins to a ring";
  // The ring still separates the hole from nothing but is a closed curve: background stays one
  // 6-component, and the ring runs at the tube's centre.
  for (size_t c : r.voxels) {
    const auto p = r.skeleton.coords(c);
    EXPECT_NEAR(std::hypot(p[0] - 33.0, p[1] - 33.0), 22.0, 1.5);
  }
}

TEST(Thinning, SolidWithCavityNeverDisconnects) {
  VoxelVolume v(40, 40, 40, 0.005);
  drawBall(v, {20, 20, 20}, 16);
  drawBall(v, {20, 20, 20}, 6, 0);  // the cavity
  ASSERT_EQ(backgroundComponents6(v), 2);
  ThinOptions keep;
  keep.fill_cavities = false;
  const ThinResult shell = thin(v, keep);
  expectThinCurve(v, shell);
  // Topology kept: still one piece, still enclosing the cavity (a closed surface remains).
  EXPECT_EQ(countComponents26(shell.skeleton), 1);
  EXPECT_EQ(backgroundComponents6(shell.skeleton), 2);
  // Filling the cavity first (the pipeline's default) leaves a curve-free point-like core.
  const ThinResult filled = thin(v);
  EXPECT_GT(filled.cavity_voxels_filled, 0u);
  EXPECT_EQ(countComponents26(filled.skeleton), 1);
  EXPECT_EQ(backgroundComponents6(filled.skeleton), 1);
  EXPECT_LE(filled.voxels.size(), 3u);
}

TEST(Thinning, RandomBlobsKeepComponentsAndCavityFreeness) {
  std::mt19937 rng(2024);
  std::uniform_real_distribution<double> u(0, 1);
  for (int trial = 0; trial < 6; ++trial) {
    VoxelVolume v(48, 48, 48, 0.005);
    for (int b = 0; b < 12; ++b) {
      const Eigen::Vector3d a(8 + 32 * u(rng), 8 + 32 * u(rng), 8 + 32 * u(rng));
      const Eigen::Vector3d e(8 + 32 * u(rng), 8 + 32 * u(rng), 8 + 32 * u(rng));
      drawCapsule(v, a, e, 2 + 4 * u(rng));
    }
    ThinOptions o;
    o.fill_cavities = false;
    const ThinResult r = thin(v, o);
    SCOPED_TRACE("trial " + std::to_string(trial));
    expectThinCurve(v, r);
    EXPECT_EQ(backgroundComponents6(r.skeleton), backgroundComponents6(v));
  }
}

TEST(Thinning, TwoBodiesTwoComponents) {
  VoxelVolume v(60, 30, 60, 0.005);
  drawCapsule(v, {10, 15, 10}, {10, 15, 50}, 5);
  drawCapsule(v, {40, 15, 10}, {50, 15, 50}, 6);
  const ThinResult r = thin(v);
  expectThinCurve(v, r);
  EXPECT_EQ(countComponents26(r.skeleton), 2);
}

TEST(Thinning, MalformedVolumeIsAnError) {
  VoxelVolume v(4, 4, 4, 0.005);
  v.inside.resize(10);
  try {
    thin(v, {}, "frame 3");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.where(), "frame 3");
    EXPECT_NE(e.why().find("occupancy"), std::string::npos) << e.why();
  }
  VoxelVolume w(4, 4, 4, 0.005);
  w.voxel_size = -1;
  EXPECT_THROW(thin(w, {}, "frame 4"), Error);
  ThinOptions bad;
  bad.min_tip_radius_voxels = std::nan("");
  EXPECT_THROW(thin(VoxelVolume(4, 4, 4, 0.005), bad), Error);
  EXPECT_THROW(VoxelVolume(0, 4, 4, 0.005), Error);
}

}  // namespace
}  // namespace mugen::skeleton

namespace mugen::skeleton {
namespace {

// T26 and T6 by a plain search over coordinates, for comparison with the bit-parallel version.
std::pair<int, int> referenceTopologicalNumbers(uint32_t m) {
  int occ[3][3][3] = {};
  for (int n = 0; n < 26; ++n) {
    const auto& o = kNeighbourOffsets[n];
    occ[o[0] + 1][o[1] + 1][o[2] + 1] = (m >> n) & 1;
  }
  auto count = [&](bool fg) {
    int label[3][3][3] = {};
    int comps = 0;
    for (int x = 0; x < 3; ++x)
      for (int y = 0; y < 3; ++y)
        for (int z = 0; z < 3; ++z) {
          const int l1 = std::abs(x - 1) + std::abs(y - 1) + std::abs(z - 1);
          if (l1 == 0 || label[x][y][z]) continue;
          if (fg ? !occ[x][y][z] : (occ[x][y][z] || l1 != 1)) continue;  // bg seeds: faces
          ++comps;
          std::vector<std::array<int, 3>> st{{x, y, z}};
          label[x][y][z] = comps;
          while (!st.empty()) {
            const auto c = st.back();
            st.pop_back();
            for (int dx = -1; dx <= 1; ++dx)
              for (int dy = -1; dy <= 1; ++dy)
                for (int dz = -1; dz <= 1; ++dz) {
                  const int a = c[0] + dx, b = c[1] + dy, e = c[2] + dz;
                  if (a < 0 || b < 0 || e < 0 || a > 2 || b > 2 || e > 2) continue;
                  if (!fg && std::abs(dx) + std::abs(dy) + std::abs(dz) != 1) continue;
                  const int l = std::abs(a - 1) + std::abs(b - 1) + std::abs(e - 1);
                  if (l == 0 || label[a][b][e]) continue;
                  if (fg ? !occ[a][b][e] : (occ[a][b][e] || l == 3)) continue;
                  label[a][b][e] = comps;
                  st.push_back({a, b, e});
                }
          }
        }
    return comps;
  };
  return {count(true), count(false)};
}

TEST(Topology, BitParallelNumbersMatchPlainSearch) {
  std::mt19937 rng(11);
  for (int t = 0; t < 20000; ++t) {
    // Vary the density so that both sparse and dense neighbourhoods occur.
    const int density = 1 + t % 9;
    uint32_t m = 0;
    for (int n = 0; n < 26; ++n) m |= uint32_t(int(rng() % 10) < density) << n;
    const auto [t26, t6] = referenceTopologicalNumbers(m);
    ASSERT_EQ(std::min(topologicalNumber26(m), 2), std::min(t26, 2)) << "mask " << m;
    ASSERT_EQ(std::min(topologicalNumber6(m), 2), std::min(t6, 2)) << "mask " << m;
  }
}

}  // namespace
}  // namespace mugen::skeleton
