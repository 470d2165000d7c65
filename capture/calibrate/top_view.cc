#include "capture/calibrate/top_view.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/fileio.h"

namespace mugen::calib {

namespace {

cv::Scalar cameraColour(size_t i, size_t n) {
  cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar(static_cast<int>(180.0 * i / std::max<size_t>(n, 1)), 200, 230));
  cv::Mat bgr;
  cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
  const cv::Vec3b c = bgr.at<cv::Vec3b>(0, 0);
  return cv::Scalar(c[0], c[1], c[2]);
}

}  // namespace

int camerasSeeingColumn(const Rig& rig, const Eigen::AlignedBox3d& v, double x, double y) {
  int n = 0;
  for (const Camera& cam : rig.cameras) {
    bool all = true;
    for (int k = 0; k < 5 && all; ++k) {
      const Eigen::Vector3d p(x, y, v.min().z() + v.sizes().z() * k / 4.0);
      Eigen::Vector2d px;
      all = cam.project(p, &px) && cam.inImage(px);
    }
    n += all ? 1 : 0;
  }
  return n;
}

void writeRigTopView(const Rig& rig, const std::string& path, int size) {
  MUGEN_CHECK(size >= 200 && size <= 8000, path, "picture size " << size);
  Eigen::AlignedBox2d bounds;
  for (const Camera& c : rig.cameras) bounds.extend(c.center().head<2>());
  if (rig.capture_volume) {
    bounds.extend(rig.capture_volume->min().head<2>());
    bounds.extend(rig.capture_volume->max().head<2>());
  }
  if (bounds.isEmpty()) bounds.extend(Eigen::Vector2d::Zero());
  const double pad = 0.9;
  const Eigen::Vector2d lo = bounds.min() - Eigen::Vector2d(pad, pad);
  const Eigen::Vector2d hi = bounds.max() + Eigen::Vector2d(pad, pad);
  const double scale = size / std::max(hi.x() - lo.x(), hi.y() - lo.y());
  const int w = static_cast<int>(std::ceil((hi.x() - lo.x()) * scale));
  const int h = static_cast<int>(std::ceil((hi.y() - lo.y()) * scale)) + 56;
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(250, 250, 250));
  auto toPx = [&](const Eigen::Vector2d& p) {  // +X right, +Y up
    return cv::Point(static_cast<int>(std::lround((p.x() - lo.x()) * scale)),
                     static_cast<int>(std::lround((hi.y() - p.y()) * scale)));
  };
  // Grid every metre.
  for (double x = std::ceil(lo.x()); x <= hi.x(); x += 1)
    cv::line(img, toPx({x, lo.y()}), toPx({x, hi.y()}), cv::Scalar(225, 225, 225), 1);
  for (double y = std::ceil(lo.y()); y <= hi.y(); y += 1)
    cv::line(img, toPx({lo.x(), y}), toPx({hi.x(), y}), cv::Scalar(225, 225, 225), 1);
  const size_t n = rig.cameras.size();
  for (size_t i = 0; i < n; ++i) {
    const Camera& cam = rig.cameras[i];
    const cv::Scalar col = cameraColour(i, n);
    // The horizontal field of view: rays through the left and right borders of the middle row,
    // out past the far side of the volume.
    const Eigen::Vector2d c2 = cam.center().head<2>();
    const double reach = rig.capture_volume
                             ? (c2 - rig.capture_volume->center().head<2>()).norm() +
                                   rig.capture_volume->sizes().head<2>().norm()
                             : 3.0;
    std::vector<cv::Point> wedge = {toPx(c2)};
    for (int s = 0; s <= 16; ++s) {
      Eigen::Vector2d d =
          cam.unprojectRay({(cam.width - 1) * s / 16.0, (cam.height - 1) / 2.0}).head<2>();
      if (d.norm() < 1e-9) continue;
      wedge.push_back(toPx(c2 + reach * d.normalized()));
    }
    cv::Mat layer = img.clone();
    cv::fillPoly(layer, std::vector<std::vector<cv::Point>>{wedge}, col, cv::LINE_AA);
    cv::addWeighted(layer, 0.08, img, 0.92, 0, img);
    cv::polylines(img, wedge, true, col, 1, cv::LINE_AA);
  }
  if (rig.capture_volume) {
    const Eigen::AlignedBox3d& v = *rig.capture_volume;
    const int cells = 48;
    for (int i = 0; i < cells; ++i)
      for (int j = 0; j < cells; ++j) {
        const double x0 = v.min().x() + v.sizes().x() * i / cells;
        const double y0 = v.min().y() + v.sizes().y() * j / cells;
        const double x1 = v.min().x() + v.sizes().x() * (i + 1) / cells;
        const double y1 = v.min().y() + v.sizes().y() * (j + 1) / cells;
        const int k = camerasSeeingColumn(rig, v, (x0 + x1) / 2, (y0 + y1) / 2);
        const double f = n ? static_cast<double>(k) / n : 0;
        // red (no camera) .. green (every camera)
        const cv::Scalar col(120 + 60 * f, 90 + 150 * f, 230 - 180 * f);
        cv::rectangle(img, toPx({x0, y1}), toPx({x1, y0}), col, cv::FILLED);
      }
    cv::rectangle(img, toPx({v.min().x(), v.max().y()}), toPx({v.max().x(), v.min().y()}),
                  cv::Scalar(40, 40, 40), 2);
  }
  for (size_t i = 0; i < n; ++i) {
    const Camera& cam = rig.cameras[i];
    const cv::Scalar col = cameraColour(i, n);
    const Eigen::Vector3d c = cam.center();
    const Eigen::Vector3d axis = cam.world_from_cam().linear().col(2);
    Eigen::Vector2d dir = axis.head<2>();
    if (dir.norm() > 1e-6) dir.normalize();
    cv::arrowedLine(img, toPx(c.head<2>()), toPx(c.head<2>() + 0.45 * dir), col, 2, cv::LINE_AA, 0, 0.25);
    cv::circle(img, toPx(c.head<2>()), 6, col, cv::FILLED, cv::LINE_AA);
    cv::circle(img, toPx(c.head<2>()), 6, cv::Scalar(30, 30, 30), 1, cv::LINE_AA);
    std::string label = cam.name;
    if (rig.capture_volume) {
      // The share of the volume's columns this camera sees whole.
      int seen = 0, total = 0;
      for (int a = 0; a < 12; ++a)
        for (int b = 0; b < 12; ++b) {
          const Eigen::AlignedBox3d& v = *rig.capture_volume;
          const double x = v.min().x() + v.sizes().x() * (a + 0.5) / 12;
          const double y = v.min().y() + v.sizes().y() * (b + 0.5) / 12;
          Rig one;
          one.cameras = {cam};
          seen += camerasSeeingColumn(one, v, x, y);
          ++total;
        }
      label += " " + std::to_string(static_cast<int>(std::lround(100.0 * seen / total))) + "%";
    }
    cv::putText(img, label, toPx(c.head<2>() - 0.28 * dir) + cv::Point(-28, 5),
                cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(20, 20, 20), 1, cv::LINE_AA);
  }
  const std::string legend1 = "from above: +X right, +Y up, grid 1 m; wedges: horizontal fields of view";
  const std::string legend2 =
      rig.capture_volume
          ? "volume: red = no camera sees the column whole .. green = all " + std::to_string(n) +
                "; % = share of its columns a camera sees"
          : "(no capture volume in the rig)";
  cv::putText(img, legend1, cv::Point(8, h - 34), cv::FONT_HERSHEY_SIMPLEX, 0.45,
              cv::Scalar(20, 20, 20), 1, cv::LINE_AA);
  cv::putText(img, legend2, cv::Point(8, h - 12), cv::FONT_HERSHEY_SIMPLEX, 0.45,
              cv::Scalar(20, 20, 20), 1, cv::LINE_AA);
  std::vector<uint8_t> png;
  MUGEN_CHECK(cv::imencode(".png", img, png), path, "PNG encoding failed");
  writeFileAtomic(path, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
}

}  // namespace mugen::calib
