#include "preprocess/skeleton/distance.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <limits>

namespace mugen::skeleton {
namespace {

constexpr int64_t kFar = int64_t(1) << 40;

// One line of the separable transform: out[q] = min_p (f[p] + (q-p)^2), f = kFar meaning "no
// site". Beyond both ends of the line lies outside, so the ends act as sites at index -1 and n.
void envelopeLine(const int64_t* f, int64_t* out, int n, std::vector<int>& v, std::vector<double>& z) {
  v.resize(n + 1);
  z.resize(n + 2);
  int k = -1;
  for (int q = 0; q < n; ++q) {
    if (f[q] >= kFar) continue;
    if (k < 0) {
      k = 0;
      v[0] = q;
      z[0] = -std::numeric_limits<double>::infinity();
      z[1] = std::numeric_limits<double>::infinity();
      continue;
    }
    double s = 0;
    while (k >= 0) {
      const int p = v[k];
      s = (double(f[q] + int64_t(q) * q) - double(f[p] + int64_t(p) * p)) / (2.0 * (q - p));
      if (s <= z[k]) --k; else break;
    }
    ++k;
    v[k] = q;
    z[k] = k == 0 ? -std::numeric_limits<double>::infinity() : s;
    z[k + 1] = std::numeric_limits<double>::infinity();
  }
  int j = 0;
  for (int q = 0; q < n; ++q) {
    const int64_t edge = std::min<int64_t>(int64_t(q + 1) * (q + 1), int64_t(n - q) * (n - q));
    int64_t best = edge;
    if (k >= 0) {
      while (z[j + 1] < q) ++j;
      const int64_t d = q - v[j];
      best = std::min(best, f[v[j]] + d * d);
    }
    out[q] = best;
  }
}

}  // namespace

std::vector<uint32_t> squaredDistanceTransform(const VoxelVolume& vol) {
  const int nx = vol.dims[0], ny = vol.dims[1], nz = vol.dims[2];
  std::vector<int64_t> g(vol.size());
  for (size_t i = 0; i < vol.size(); ++i) g[i] = vol.inside[i] ? kFar : 0;
  // Pass along x, then y, then z; each line is independent, so the result does not depend on
  // how TBB splits the lines.
  tbb::parallel_for(0, ny * nz, [&](int line) {
    std::vector<int> v;
    std::vector<double> z;
    std::vector<int64_t> f(nx), out(nx);
    int64_t* base = &g[size_t(line) * nx];
    std::copy(base, base + nx, f.begin());
    envelopeLine(f.data(), out.data(), nx, v, z);
    std::copy(out.begin(), out.end(), base);
  });
  tbb::parallel_for(0, nx * nz, [&](int line) {
    const int i = line % nx, k = line / nx;
    std::vector<int> v;
    std::vector<double> z;
    std::vector<int64_t> f(ny), out(ny);
    for (int j = 0; j < ny; ++j) f[j] = g[vol.index(i, j, k)];
    envelopeLine(f.data(), out.data(), ny, v, z);
    for (int j = 0; j < ny; ++j) g[vol.index(i, j, k)] = out[j];
  });
  tbb::parallel_for(0, nx * ny, [&](int line) {
    const int i = line % nx, j = line / nx;
    std::vector<int> v;
    std::vector<double> z;
    std::vector<int64_t> f(nz), out(nz);
    for (int k = 0; k < nz; ++k) f[k] = g[vol.index(i, j, k)];
    envelopeLine(f.data(), out.data(), nz, v, z);
    for (int k = 0; k < nz; ++k) g[vol.index(i, j, k)] = out[k];
  });
  std::vector<uint32_t> d(vol.size());
  for (size_t i = 0; i < vol.size(); ++i)
    d[i] = vol.inside[i] ? uint32_t(std::min<int64_t>(g[i], std::numeric_limits<uint32_t>::max())) : 0;
  return d;
}

}  // namespace mugen::skeleton
