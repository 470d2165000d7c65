#include "preprocess/skeleton/voxel_volume.h"

#include <cmath>
#include <algorithm>

#include "core/error.h"
#include "core/union_find.h"

namespace mugen::skeleton {

VoxelVolume::VoxelVolume(int nx, int ny, int nz, double voxel, Eigen::Vector3d world_origin_)
    : dims{nx, ny, nz}, voxel_size(voxel), world_origin(world_origin_) {
  MUGEN_CHECK(nx > 0 && ny > 0 && nz > 0, "voxel volume",
              "box dimensions must be positive, got " << nx << "x" << ny << "x" << nz);
  inside.assign(size(), 0);
}

Eigen::Vector3f VoxelVolume::worldPosition(size_t idx) const {
  const auto c = coords(idx);
  return (world_origin + voxel_size * Eigen::Vector3d(origin_ijk[0] + c[0], origin_ijk[1] + c[1],
                                                      origin_ijk[2] + c[2]))
      .cast<float>();
}

size_t VoxelVolume::insideCount() const {
  size_t n = 0;
  for (uint8_t b : inside) n += b != 0;
  return n;
}

void VoxelVolume::validate(const std::string& where) const {
  MUGEN_CHECK(dims[0] > 0 && dims[1] > 0 && dims[2] > 0, where,
              "voxel box dimensions must be positive, got " << dims[0] << "x" << dims[1] << "x"
                                                            << dims[2]);
  MUGEN_CHECK(inside.size() == size(), where,
              "voxel box " << dims[0] << "x" << dims[1] << "x" << dims[2] << " needs " << size()
                           << " occupancy entries, has " << inside.size());
  MUGEN_CHECK(std::isfinite(voxel_size) && voxel_size > 0, where,
              "voxel size must be positive and finite, got " << voxel_size);
}

VoxelVolume padded(const VoxelVolume& v, int margin) {
  VoxelVolume out(v.dims[0] + 2 * margin, v.dims[1] + 2 * margin, v.dims[2] + 2 * margin,
                  v.voxel_size, v.world_origin);
  for (int a = 0; a < 3; ++a) out.origin_ijk[a] = v.origin_ijk[a] - margin;
  for (int k = 0; k < v.dims[2]; ++k)
    for (int j = 0; j < v.dims[1]; ++j) {
      const uint8_t* src = &v.inside[v.index(0, j, k)];
      std::copy(src, src + v.dims[0], &out.inside[out.index(margin, j + margin, k + margin)]);
    }
  return out;
}

namespace {

// Runs of equal-valued voxels along x: labelling runs instead of voxels makes the component
// passes over the box cost about one comparison per voxel and one union per run.
struct Run {
  int x0, x1;  // inclusive
  int j, k;
};

struct Runs {
  std::vector<Run> runs;
  std::vector<size_t> row_start;  // runs of row (j,k) are [row_start[r], row_start[r+1])
  int ny = 0, nz = 0;
  size_t row(int j, int k) const { return size_t(k) * ny + j; }
};

Runs runsOf(const VoxelVolume& v, uint8_t value) {
  Runs r;
  r.ny = v.dims[1];
  r.nz = v.dims[2];
  r.row_start.reserve(size_t(r.ny) * r.nz + 1);
  for (int k = 0; k < v.dims[2]; ++k)
    for (int j = 0; j < v.dims[1]; ++j) {
      r.row_start.push_back(r.runs.size());
      const uint8_t* row = &v.inside[v.index(0, j, k)];
      int i = 0;
      while (i < v.dims[0]) {
        if ((row[i] != 0) != (value != 0)) {
          ++i;
          continue;
        }
        const int x0 = i;
        while (i < v.dims[0] && (row[i] != 0) == (value != 0)) ++i;
        r.runs.push_back(Run{x0, i - 1, j, k});
      }
    }
  r.row_start.push_back(r.runs.size());
  return r;
}

// Union-find over runs: runs of rows (j,k) and (j+dj,k+dk) are joined where their x ranges,
// widened by `widen` (0: face adjacency, 1: 26-adjacency), overlap.
std::vector<int> linkRuns(const Runs& r, bool twenty_six) {
  std::vector<int> parent(r.runs.size());
  for (size_t i = 0; i < parent.size(); ++i) parent[i] = int(i);
  const int widen = twenty_six ? 1 : 0;
  static const int kFace[2][2] = {{1, 0}, {0, 1}};
  static const int kAll[4][2] = {{1, 0}, {0, 1}, {1, 1}, {-1, 1}};
  const int (*steps)[2] = twenty_six ? kAll : kFace;
  const int nsteps = twenty_six ? 4 : 2;
  for (int k = 0; k < r.nz; ++k)
    for (int j = 0; j < r.ny; ++j)
      for (int s = 0; s < nsteps; ++s) {
        const int j2 = j + steps[s][0], k2 = k + steps[s][1];
        if (j2 < 0 || j2 >= r.ny || k2 >= r.nz) continue;
        size_t a = r.row_start[r.row(j, k)], ae = r.row_start[r.row(j, k) + 1];
        size_t b = r.row_start[r.row(j2, k2)], be = r.row_start[r.row(j2, k2) + 1];
        while (a < ae && b < be) {
          const Run& ra = r.runs[a];
          const Run& rb = r.runs[b];
          if (ra.x0 - widen <= rb.x1 && rb.x0 <= ra.x1 + widen)
            parent[findRoot(parent, int(a))] = findRoot(parent, int(b));
          // Advance the run that ends first.
          if (ra.x1 < rb.x1) ++a; else ++b;
        }
      }
  return parent;
}

}  // namespace

int countComponents26(const VoxelVolume& v, std::vector<int>* labels_out) {
  const Runs r = runsOf(v, 1);
  std::vector<int> parent = linkRuns(r, true);
  // Components numbered in the order of their first voxel in memory.
  std::vector<int> label(r.runs.size(), -1);
  int n = 0;
  for (size_t i = 0; i < r.runs.size(); ++i) {
    const int root = findRoot(parent, int(i));
    if (label[root] < 0) label[root] = n++;
    label[i] = label[root];
  }
  if (labels_out) {
    labels_out->assign(v.size(), -1);
    for (size_t i = 0; i < r.runs.size(); ++i) {
      const Run& run = r.runs[i];
      std::fill_n(labels_out->begin() + v.index(run.x0, run.j, run.k), run.x1 - run.x0 + 1,
                  label[i]);
    }
  }
  return n;
}

size_t fillCavities(VoxelVolume& v) {
  // Outside voxels face-connected to the box border are the true outside; the rest are cavities.
  const Runs r = runsOf(v, 0);
  std::vector<int> parent = linkRuns(r, false);
  std::vector<uint8_t> open(r.runs.size(), 0);
  for (size_t i = 0; i < r.runs.size(); ++i) {
    const Run& run = r.runs[i];
    if (run.x0 == 0 || run.x1 == v.dims[0] - 1 || run.j == 0 || run.j == v.dims[1] - 1 ||
        run.k == 0 || run.k == v.dims[2] - 1)
      open[findRoot(parent, int(i))] = 1;
  }
  size_t filled = 0;
  for (size_t i = 0; i < r.runs.size(); ++i) {
    if (open[findRoot(parent, int(i))]) continue;
    const Run& run = r.runs[i];
    std::fill_n(v.inside.begin() + v.index(run.x0, run.j, run.k), run.x1 - run.x0 + 1, 1);
    filled += run.x1 - run.x0 + 1;
  }
  return filled;
}

}  // namespace mugen::skeleton
