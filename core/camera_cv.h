// Conversions between mugen::Camera and OpenCV's matrices (cameraMatrix, distCoeffs, rvec, tvec).
#pragma once

#include <opencv2/core.hpp>

#include "core/camera.h"

namespace mugen {

cv::Mat cameraMatrixCv(const Camera& cam);      // 3x3 CV_64F
cv::Mat distCoeffsCv(const Camera& cam);        // 1x5 CV_64F: k1 k2 p1 p2 k3
cv::Mat rvecCv(const Camera& cam);              // 3x1 CV_64F Rodrigues of cam_from_world
cv::Mat tvecCv(const Camera& cam);              // 3x1 CV_64F translation of cam_from_world

// Builds a camera from OpenCV's matrices. `dist` may have 4, 5 or more coefficients (only the
// first five are used; more than five with non-zero extras is an error). `rotation` is a
// Rodrigues vector (3x1 or 1x3) or a 3x3 matrix; `translation` is 3x1 in metres.
Camera cameraFromCv(const std::string& name, cv::Size size, const cv::Mat& camera_matrix,
                    const cv::Mat& dist, const cv::Mat& rotation, const cv::Mat& translation,
                    const std::string& where);

}  // namespace mugen
