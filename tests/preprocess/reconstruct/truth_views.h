// Where the studio's cameras see a ground-truth surface: a depth map of the true mesh per camera.
// Comparisons of a reconstruction with its ground truth keep to the surface some camera sees
// (the reconstruction tests, and the cast survey, tests/bench/cast_survey_bench.cc).
#pragma once

#include <vector>

#include "core/camera.h"
#include "core/mesh.h"
#include "preprocess/reconstruct/colour.h"

namespace mugen::test {

// Where a camera sees the true surface: its depth map of the ground truth at full resolution.
struct GroundTruthViews {
  std::vector<reconstruct::DepthMap> depths;
  const std::vector<Camera>& cameras;
  GroundTruthViews(const Mesh& gt, const std::vector<Camera>& cams) : cameras(cams) {
    for (const Camera& c : cams) depths.push_back(reconstruct::renderDepth(gt, c, 1.0));
  }
  bool seen(const Eigen::Vector3d& p) const {
    for (size_t c = 0; c < cameras.size(); ++c)
      if (reconstruct::visibleIn(depths[c], cameras[c], p, 0.005)) return true;
    return false;
  }
};

}  // namespace mugen::test
