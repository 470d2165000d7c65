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
double maskIoU(const cv::Mat& a, const cv::Mat& b);

}  // namespace mugen::test
