#include "capture/calibrate/detect.h"

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "core/error.h"

namespace mugen::calib {

const char* detectStatusName(DetectStatus s) {
  switch (s) {
    case DetectStatus::kFound: return "found";
    case DetectStatus::kNoBoard: return "no board";
    case DetectStatus::kPartial: return "partial";
    case DetectStatus::kBlurry: return "blurry";
    case DetectStatus::kLargerBoard: return "larger board";
  }
  return "?";
}

namespace {

cv::Mat grayOf(const Image& image) {
  const Image rgb = toRgb8(image);
  const cv::Mat m(rgb.height, rgb.width, CV_8UC3, const_cast<uint8_t*>(rgb.data.data()));
  cv::Mat gray;
  cv::cvtColor(m, gray, cv::COLOR_RGB2GRAY);
  return gray;
}

// Mean grey level in a small window around a sub-pixel point; NaN outside the image.
double sampleGray(const cv::Mat& gray, const Eigen::Vector2d& p, int half = 1) {
  if (!p.allFinite() || std::abs(p.x()) > 1e6 || std::abs(p.y()) > 1e6) return std::nan("");
  const int x = static_cast<int>(std::lround(p.x())), y = static_cast<int>(std::lround(p.y()));
  if (x - half < 0 || y - half < 0 || x + half >= gray.cols || y + half >= gray.rows)
    return std::nan("");
  double sum = 0;
  for (int dy = -half; dy <= half; ++dy)
    for (int dx = -half; dx <= half; ++dx) sum += gray.at<uint8_t>(y + dy, x + dx);
  return sum / ((2 * half + 1) * (2 * half + 1));
}

// Board (x, y) in squares -> pixel, through the homography of the detected corners.
struct BoardToImage {
  cv::Mat h;
  Eigen::Vector2d operator()(double sx, double sy) const {
    const double* m = h.ptr<double>();
    const double w = m[6] * sx + m[7] * sy + m[8];
    return {(m[0] * sx + m[1] * sy + m[2]) / w, (m[3] * sx + m[4] * sy + m[5]) / w};
  }
};

// The detector reads a grid up to its symmetries: mirrored (a row reversed) and turned half way.
// Mirroring is undone by the orientation a board seen from its printed face must have in the
// image; the half turn by the colour of the squares (square (0,0) is black).
void orderLikeSpec(const cv::Mat& gray, const BoardSpec& b, std::vector<cv::Point2f>& c) {
  const int cols = b.cols, rows = b.rows;
  auto at = [&](int col, int row) -> cv::Point2f& { return c[row * cols + col]; };
  const cv::Point2f ax = at(cols - 1, 0) - at(0, 0), ay = at(0, rows - 1) - at(0, 0);
  if (ax.x * ay.y - ax.y * ay.x < 0)
    for (int r = 0; r < rows; ++r) std::reverse(c.begin() + r * cols, c.begin() + (r + 1) * cols);
  double score = 0;  // > 0: the squares that should be black are brighter
  for (int j = 0; j + 1 < rows; ++j)
    for (int i = 0; i + 1 < cols; ++i) {
      const cv::Point2f m = (at(i, j) + at(i + 1, j) + at(i, j + 1) + at(i + 1, j + 1)) * 0.25f;
      const double g = sampleGray(gray, {m.x, m.y});
      if (std::isfinite(g)) score += BoardSpec::squareIsBlack(i, j) ? g : -g;
    }
  if (score > 0) std::reverse(c.begin(), c.end());
}

}  // namespace

Detection detectBoard(const Image& image, const BoardSpec& b, const DetectOptions& o) {
  Detection d;
  MUGEN_CHECK(image.width > 0 && image.height > 0 && image.data.size() == image.expectedSize(),
              "board detection", "image of " << image.width << "x" << image.height << " with "
                                             << image.data.size() << " bytes");
  const cv::Mat gray = grayOf(image);
  const cv::Size pattern(b.cols, b.rows);
  std::vector<cv::Point2f> c;
  bool found = false;
  if (o.method == DetectMethod::kSectorBased) {
    found = cv::findChessboardCornersSB(
        gray, pattern, c, cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_EXHAUSTIVE | cv::CALIB_CB_ACCURACY);
  } else {
    found = cv::findChessboardCorners(
        gray, pattern, c,
        cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_FAST_CHECK);
  }
  if (!found || static_cast<int>(c.size()) != b.cornerCount()) {
    d.reason = "no " + std::to_string(b.cols) + "x" + std::to_string(b.rows) + " board found";
    return d;
  }
  // Refinement window: a third of the smallest square edge, so that it never reaches the next
  // corner.
  double min_edge = 1e9;
  for (int r = 0; r < b.rows; ++r)
    for (int col = 0; col < b.cols; ++col) {
      const cv::Point2f p = c[r * b.cols + col];
      if (col + 1 < b.cols) min_edge = std::min<double>(min_edge, cv::norm(c[r * b.cols + col + 1] - p));
      if (r + 1 < b.rows) min_edge = std::min<double>(min_edge, cv::norm(c[(r + 1) * b.cols + col] - p));
    }
  if (o.method == DetectMethod::kClassic) {
    const int win = std::clamp(static_cast<int>(min_edge / 3), 2, 11);
    cv::cornerSubPix(gray, c, cv::Size(win, win), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-4));
  }
  orderLikeSpec(gray, b, c);
  for (const cv::Point2f& p : c) d.corners.emplace_back(p.x, p.y);

  // Partial: corners at the border, or the outer squares cut off.
  std::vector<cv::Point2f> grid;
  for (int r = 0; r < b.rows; ++r)
    for (int col = 0; col < b.cols; ++col) grid.emplace_back(col, r);
  BoardToImage to_image{cv::findHomography(grid, c)};
  const double w = gray.cols, h = gray.rows, m = o.border_px;
  auto inside = [&](const Eigen::Vector2d& p, double margin) {
    return p.x() >= margin && p.y() >= margin && p.x() <= w - 1 - margin && p.y() <= h - 1 - margin;
  };
  for (const Eigen::Vector2d& p : d.corners)
    if (!inside(p, m)) {
      std::ostringstream os;
      os << "a corner at (" << p.x() << ", " << p.y() << ") lies within " << m
         << " px of the image border";
      d.status = DetectStatus::kPartial;
      d.reason = os.str();
      return d;
    }
  if (!to_image.h.empty()) {
    const double xs[2] = {-1, static_cast<double>(b.cols)}, ys[2] = {-1, static_cast<double>(b.rows)};
    for (double x : xs)
      for (double y : ys)
        if (!inside(to_image(x, y), 0)) {
          d.status = DetectStatus::kPartial;
          d.reason = "the outer squares leave the image";
          return d;
        }
    // A board larger than the spec: beyond the outer squares the checker pattern goes on
    // instead of the plain margin. Compare the alternation there with the one just inside.
    double inner = 0, outer = 0;
    int n_inner = 0, n_outer = 0;
    auto ring = [&](int k, double& acc, int& n) {
      // squares whose index is -k or cols+k-2 (x), -k or rows+k-2 (y), centres at +0.5
      for (int i = -k; i <= b.cols + k - 2; ++i)
        for (int j = -k; j <= b.rows + k - 2; ++j) {
          if (i != -k && i != b.cols + k - 2 && j != -k && j != b.rows + k - 2) continue;
          const double g = sampleGray(gray, to_image(i + 0.5, j + 0.5));
          if (!std::isfinite(g)) continue;
          acc += BoardSpec::squareIsBlack(i, j) ? -g : g;
          ++n;
        }
    };
    ring(1, inner, n_inner);
    if (b.margin_m >= 0.5 * b.square_m) ring(2, outer, n_outer);
    if (n_inner > 0 && n_outer > 0) {
      inner /= n_inner;
      outer /= n_outer;
      if (inner > 10 && std::abs(outer) > 0.5 * inner) {
        d.status = DetectStatus::kLargerBoard;
        d.reason = "the checker pattern continues beyond the " + std::to_string(b.cols) + "x" +
                   std::to_string(b.rows) + " corners of the spec: the board has more squares";
        return d;
      }
    }
  }

  const cv::Scalar sharp = cv::estimateChessboardSharpness(gray, pattern, c);
  d.edge_width_px = sharp[0];
  if (!(d.edge_width_px <= o.max_edge_width_px)) {
    std::ostringstream os;
    os << "blurry: edges " << d.edge_width_px << " px wide (limit " << o.max_edge_width_px << ")";
    d.status = DetectStatus::kBlurry;
    d.reason = os.str();
    return d;
  }
  d.status = DetectStatus::kFound;
  return d;
}

}  // namespace mugen::calib
