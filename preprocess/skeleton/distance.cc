#include "preprocess/skeleton/distance.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <limits>

namespace mugen::skeleton {
namespace {

// Larger than any squared distance in a box that fits in memory, small enough to add to.
constexpr uint32_t kFar = 1u << 30;

// One line of the separable transform, in place with a stride: d[q] = min_p (f[p] + (q-p)^2),
// f = kFar meaning "no site". Beyond both ends of the line lies outside, so the ends act as
// sites at index -1 and n.
struct Line {
  std::vector<uint32_t> f;
  std::vector<int> v;
  std::vector<double> z;

  void run(uint32_t* d, int n_line, size_t stride) {
    // Only the span from the first to the last inside voxel needs the envelope: the outside
    // voxel (or the box's edge) just beyond each end of the span is nearer to every voxel of
    // the span than any site further out.
    int lo = -1, hi = -1;
    for (int q = 0; q < n_line; ++q)
      if (d[q * stride] != 0) {
        if (lo < 0) lo = q;
        hi = q;
      }
    if (lo < 0) return;
    const int n = hi - lo + 1;
    d += size_t(lo) * stride;
    f.resize(n);
    for (int q = 0; q < n; ++q) f[q] = d[q * stride];
    v.resize(n + 1);
    z.resize(n + 2);
    int k = -1;
    for (int q = 0; q < n; ++q) {
      if (f[q] >= kFar) continue;
      double s = 0;
      while (k >= 0) {
        const int p = v[k];
        s = ((double(f[q]) + double(q) * q) - (double(f[p]) + double(p) * p)) / (2.0 * (q - p));
        if (s <= z[k]) --k; else break;
      }
      ++k;
      v[k] = q;
      z[k] = k == 0 ? -std::numeric_limits<double>::infinity() : s;
      z[k + 1] = std::numeric_limits<double>::infinity();
    }
    int j = 0;
    for (int q = 0; q < n; ++q) {
      if (f[q] == 0) continue;  // outside stays 0
      int64_t best = std::min<int64_t>(int64_t(q + 1) * (q + 1), int64_t(n - q) * (n - q));
      if (k >= 0) {
        while (z[j + 1] < q) ++j;
        const int64_t dq = q - v[j];
        best = std::min<int64_t>(best, int64_t(f[v[j]]) + dq * dq);
      }
      d[q * stride] = uint32_t(std::min<int64_t>(best, kFar));
    }
  }
};

}  // namespace

std::vector<uint32_t> squaredDistanceTransform(const VoxelVolume& vol) {
  const int nx = vol.dims[0], ny = vol.dims[1], nz = vol.dims[2];
  const size_t plane = size_t(nx) * ny;
  std::vector<uint32_t> g(vol.size());
  for (size_t i = 0; i < vol.size(); ++i) g[i] = vol.inside[i] ? kFar : 0;
  // x and y passes slice by slice (a slice is contiguous); each line is independent, so the
  // result does not depend on how TBB splits the work.
  tbb::parallel_for(0, nz, [&](int k) {
    Line line;
    uint32_t* slice = &g[k * plane];
    for (int j = 0; j < ny; ++j) line.run(slice + size_t(j) * nx, nx, 1);
    for (int i = 0; i < nx; ++i) line.run(slice + i, ny, nx);
  });
  // z pass: a plane of fixed y gathered into a buffer (rows of x are contiguous in the box), so
  // that the column walks stay in cache.
  tbb::parallel_for(0, ny, [&](int j) {
    Line line;
    std::vector<uint32_t> buf(size_t(nx) * nz);
    for (int k = 0; k < nz; ++k)
      std::copy_n(&g[k * plane + size_t(j) * nx], nx, &buf[size_t(k) * nx]);
    for (int i = 0; i < nx; ++i) line.run(&buf[i], nz, nx);
    for (int k = 0; k < nz; ++k)
      std::copy_n(&buf[size_t(k) * nx], nx, &g[k * plane + size_t(j) * nx]);
  });
  return g;
}

}  // namespace mugen::skeleton
