// Ground-truth silhouettes for the studio tests: a mesh projected through Camera::project and
// rasterised on the CPU with pixel-centre sampling, independently of the GL renderer.
#pragma once

#include <opencv2/core.hpp>

#include "core/camera.h"
#include "core/mesh.h"

namespace mugen::test {

// CV_8UC1, 255 where a pixel centre lies inside the projection of any triangle.
cv::Mat projectMeshMask(const Mesh& mesh, const Camera& cam);
// |a & b| / |a | b| of two binary masks (non-zero = set); 1 when both are empty.
inline double maskIoU(const cv::Mat& a, const cv::Mat& b) {
  CV_Assert(a.size() == b.size() && a.type() == CV_8UC1 && b.type() == CV_8UC1);
  size_t inter = 0, uni = 0;
  for (int y = 0; y < a.rows; ++y) {
    const uint8_t* pa = a.ptr<uint8_t>(y);
    const uint8_t* pb = b.ptr<uint8_t>(y);
    for (int x = 0; x < a.cols; ++x) {
      inter += pa[x] && pb[x];
      uni += pa[x] || pb[x];
    }
  }
  return uni == 0 ? 1.0 : double(inter) / uni;
}

}  // namespace mugen::test
