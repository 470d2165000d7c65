// Copies between cv::Mat and Image, for the sources that already use OpenCV (keep this header
// out of widely included ones).
#pragma once

#include <opencv2/core.hpp>
#include <string>

#include "core/image.h"

namespace mugen {

// The pixels of `m` (rows may be padded) as an Image of `format`; m's element size must be
// format's bytes per pixel (CV_8UC1 for kMono8, CV_8UC3 for kRgb8, CV_16UC1 for kMono16).
Image imageFromMat(const cv::Mat& m, PixelFormat format);

}  // namespace mugen
