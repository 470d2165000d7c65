#include "preprocess/link/heatmap.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace mugen::link {

std::vector<uint8_t> renderHeatmapPng(const PairResult& p,
                                      const std::vector<TransitionCandidate>& transitions,
                                      double threshold) {
  MUGEN_CHECK(p.rows > 0 && p.cols > 0, "heatmap", "empty cost matrix " << p.rows << " x " << p.cols);
  // Small clips are drawn with big cells so that a 50-frame clip is still readable.
  const int scale = std::max(1, 300 / std::max(p.rows, p.cols));
  constexpr int kBar = 6;
  cv::Mat level(p.rows, p.cols, CV_8UC1);
  for (int i = 0; i < p.rows; ++i)
    for (int j = 0; j < p.cols; ++j) {
      const float w = p.windowAt(i, j);
      level.at<uint8_t>(i, j) = std::isfinite(w) ? static_cast<uint8_t>(std::clamp(w / (2 * threshold), 0.0, 1.0) * 255) : 0;
    }
  cv::Mat colour;
  cv::applyColorMap(level, colour, cv::COLORMAP_VIRIDIS);
  for (int i = 0; i < p.rows; ++i)
    for (int j = 0; j < p.cols; ++j) {
      const float w = p.windowAt(i, j);
      cv::Vec3b& c = colour.at<cv::Vec3b>(i, j);
      if (p.excluded(i, j)) c = cv::Vec3b(60, 60, 60);
      else if (!std::isfinite(w)) c = cv::Vec3b(0, 0, 0);
      else if (w > threshold) c = cv::Vec3b(c[0] / 2, c[1] / 2, c[2] / 2);
    }
  cv::Mat big;
  cv::resize(colour, big, cv::Size(p.cols * scale, p.rows * scale), 0, 0, cv::INTER_NEAREST);
  cv::Mat img(big.rows, big.cols + kBar, CV_8UC3, cv::Scalar(255, 255, 255));
  big.copyTo(img(cv::Rect(kBar, 0, big.cols, big.rows)));
  for (int i = 0; i < p.rows; ++i)
    if (!p.transitionable.empty() && p.transitionable[i])
      cv::rectangle(img, cv::Rect(0, i * scale, kBar - 1, scale), cv::Scalar(0, 200, 0), cv::FILLED);
  for (int t : p.transitions) {
    const TransitionCandidate& c = transitions.at(t);
    const cv::Point centre(kBar + static_cast<int>(c.to_frame) * scale + scale / 2,
                           static_cast<int>(c.from_frame) * scale + scale / 2);
    cv::circle(img, centre, std::max(3, scale), cv::Scalar(0, 0, 255), std::max(1, scale / 3), cv::LINE_AA);
  }
  std::vector<uint8_t> png;
  MUGEN_CHECK(cv::imencode(".png", img, png), "heatmap", "OpenCV could not encode the PNG");
  return png;
}

}  // namespace mugen::link
