#include "capture/monitor/render.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

#include "core/error.h"

namespace mugen::capture::monitor {

namespace {

// A pinhole looking at the volume's centre from the orbit (OpenCV axes: x right, y down, z ahead).
struct ViewCam {
  Eigen::Vector3d eye, right, down, ahead;
  double f = 1, cx = 0, cy = 0;
  bool project(const Eigen::Vector3d& p, double* u, double* v, double* z) const {
    const Eigen::Vector3d q = p - eye;
    *z = ahead.dot(q);
    if (*z <= 1e-3) return false;
    *u = cx + f * right.dot(q) / *z;
    *v = cy + f * down.dot(q) / *z;
    return true;
  }
};

ViewCam orbitCamera(const Eigen::AlignedBox3d& volume, double azimuth, int w, int h) {
  constexpr double kFov = 40 * M_PI / 180, kElevation = 20 * M_PI / 180;
  const Eigen::Vector3d c = volume.center();
  const double radius = 0.5 * volume.sizes().norm();
  const double dist = 1.05 * radius / std::sin(kFov / 2);
  ViewCam cam;
  cam.eye = c + dist * Eigen::Vector3d(std::cos(kElevation) * std::cos(azimuth),
                                       std::cos(kElevation) * std::sin(azimuth), std::sin(kElevation));
  cam.ahead = (c - cam.eye).normalized();
  cam.right = cam.ahead.cross(Eigen::Vector3d::UnitZ()).normalized();
  cam.down = cam.ahead.cross(cam.right);
  cam.f = 0.5 * std::min(w, h) / std::tan(kFov / 2);
  cam.cx = 0.5 * w;
  cam.cy = 0.5 * h;
  return cam;
}

void drawLine(cv::Mat& m, const ViewCam& cam, const Eigen::Vector3d& a, const Eigen::Vector3d& b, cv::Scalar colour) {
  double ua, va, za, ub, vb, zb;
  if (!cam.project(a, &ua, &va, &za) || !cam.project(b, &ub, &vb, &zb)) return;
  cv::line(m, cv::Point(cvRound(ua), cvRound(va)), cv::Point(cvRound(ub), cvRound(vb)), colour, 1, cv::LINE_AA);
}

void drawVolume(cv::Mat& m, const ViewCam& cam, const Eigen::AlignedBox3d& vol) {
  const Eigen::Vector3d lo = vol.min(), hi = vol.max();
  // The floor: a half-metre grid over the volume's footprint.
  for (double x = std::ceil(lo.x() / 0.5) * 0.5; x <= hi.x() + 1e-9; x += 0.5)
    drawLine(m, cam, {x, lo.y(), lo.z()}, {x, hi.y(), lo.z()}, cv::Scalar(70, 70, 70));
  for (double y = std::ceil(lo.y() / 0.5) * 0.5; y <= hi.y() + 1e-9; y += 0.5)
    drawLine(m, cam, {lo.x(), y, lo.z()}, {hi.x(), y, lo.z()}, cv::Scalar(70, 70, 70));
  // The box's twelve edges.
  for (int e = 0; e < 12; ++e) {
    const int axis = e / 4, k = e % 4;
    Eigen::Vector3d a, b;
    for (int d = 0, bit = 0; d < 3; ++d) {
      if (d == axis) {
        a[d] = lo[d];
        b[d] = hi[d];
      } else {
        a[d] = b[d] = (k >> bit++) & 1 ? hi[d] : lo[d];
      }
    }
    drawLine(m, cam, a, b, cv::Scalar(90, 170, 255));
  }
}

}  // namespace

Image renderHull(const HullResult& hull, const Eigen::AlignedBox3d& volume, double voxel_m, double azimuth_rad,
                 int width, int height) {
  Image out;
  out.width = width;
  out.height = height;
  out.format = PixelFormat::kRgb8;
  out.data.assign(out.expectedSize(), 24);
  cv::Mat m(height, width, CV_8UC3, out.data.data());
  const ViewCam cam = orbitCamera(volume, azimuth_rad, width, height);
  drawVolume(m, cam, volume);
  std::vector<float> depth(static_cast<size_t>(width) * height, std::numeric_limits<float>::infinity());
  for (const Surfel& s : hull.surface) {
    const Eigen::Vector3d p = s.position.cast<double>();
    double u, v, z;
    if (!cam.project(p, &u, &v, &z)) continue;
    const int size = std::max(1, static_cast<int>(std::ceil(1.2 * cam.f * voxel_m / z)));
    const Eigen::Vector3d to_eye = (cam.eye - p).normalized();
    const double shade = 0.35 + 0.65 * std::max(0.0, s.normal.cast<double>().dot(to_eye));
    uint8_t rgb[3];
    for (int c = 0; c < 3; ++c) rgb[c] = static_cast<uint8_t>(std::min(255.0, s.rgb[c] * shade));
    const int u0 = static_cast<int>(u) - size / 2, v0 = static_cast<int>(v) - size / 2;
    for (int y = std::max(0, v0); y < std::min(height, v0 + size); ++y)
      for (int x = std::max(0, u0); x < std::min(width, u0 + size); ++x) {
        const size_t i = static_cast<size_t>(y) * width + x;
        if (z >= depth[i]) continue;
        depth[i] = static_cast<float>(z);
        std::copy_n(rgb, 3, out.data.data() + 3 * i);
      }
  }
  return out;
}

Image composeMonitor(const std::vector<CameraView>& views, const Image& hull_panel, const std::string& caption,
                     int tile_width) {
  constexpr int kGap = 4, kCaption = 24;
  const int cols = std::max(1, std::min<int>(4, static_cast<int>(views.size())));
  const int rows = static_cast<int>((views.size() + cols - 1) / cols);
  int tile_h = tile_width * 3 / 4;
  for (const auto& v : views)
    if (v.width > 0) tile_h = std::max(tile_h, tile_width * v.height / v.width);
  const int tiles_w = cols * (tile_width + kGap) + kGap, tiles_h = rows * (tile_h + kGap) + kGap;
  Image out;
  out.format = PixelFormat::kRgb8;
  out.width = tiles_w + hull_panel.width + kGap;
  out.height = std::max(tiles_h, hull_panel.height + 2 * kGap) + kCaption;
  out.data.assign(out.expectedSize(), 12);
  cv::Mat canvas(out.height, out.width, CV_8UC3, out.data.data());
  for (size_t i = 0; i < views.size(); ++i) {
    const CameraView& v = views[i];
    const int x0 = kGap + static_cast<int>(i % cols) * (tile_width + kGap);
    const int y0 = kGap + static_cast<int>(i / cols) * (tile_h + kGap);
    const cv::Rect r(x0, y0, tile_width, tile_h);
    if (v.width > 0 && v.rgb.size() == static_cast<size_t>(v.width) * v.height * 3) {
      cv::Mat img(v.height, v.width, CV_8UC3, const_cast<uint8_t*>(v.rgb.data()));
      cv::Mat tinted = img.clone();
      if (v.mask.size() == static_cast<size_t>(v.width) * v.height)
        for (size_t p = 0; p < v.mask.size(); ++p)
          if (v.mask[p]) {
            uint8_t* q = tinted.data + 3 * p;
            q[0] = static_cast<uint8_t>(q[0] / 2);
            q[1] = static_cast<uint8_t>(q[1] / 2 + 120);
            q[2] = static_cast<uint8_t>(q[2] / 2);
          }
      cv::resize(tinted, canvas(r), r.size(), 0, 0, cv::INTER_AREA);
    }
    const bool warn = !v.warnings.empty();
    cv::rectangle(canvas, r, warn ? cv::Scalar(255, 60, 40) : cv::Scalar(60, 200, 60), 2);
    cv::rectangle(canvas, cv::Rect(x0, y0, tile_width, 18), cv::Scalar(0, 0, 0), cv::FILLED);
    char head[96];
    std::snprintf(head, sizeof head, "%s  #%llu  sil %.0f%%", v.name.c_str(),
                  static_cast<unsigned long long>(v.frame_count), 100 * v.silhouette_share);
    cv::putText(canvas, head, {x0 + 4, y0 + 13}, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(230, 230, 230), 1, cv::LINE_AA);
    int y = y0 + tile_h - 6;
    for (auto it = v.warnings.rbegin(); it != v.warnings.rend(); ++it, y -= 15) {
      cv::rectangle(canvas, cv::Rect(x0 + 2, y - 12, tile_width - 4, 15), cv::Scalar(0, 0, 0), cv::FILLED);
      cv::putText(canvas, *it, {x0 + 4, y}, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(255, 90, 70), 1, cv::LINE_AA);
    }
  }
  if (!hull_panel.empty()) {
    cv::Mat hp(hull_panel.height, hull_panel.width, CV_8UC3, const_cast<uint8_t*>(hull_panel.data.data()));
    hp.copyTo(canvas(cv::Rect(tiles_w, kGap, hull_panel.width, hull_panel.height)));
  }
  cv::putText(canvas, caption, {kGap + 2, out.height - 8}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(220, 220, 220), 1,
              cv::LINE_AA);
  return out;
}

void writePng(const Image& rgb, const std::string& path) {
  MUGEN_CHECK(rgb.format == PixelFormat::kRgb8 && rgb.data.size() == rgb.expectedSize(), path, "not an RGB8 image");
  cv::Mat m(rgb.height, rgb.width, CV_8UC3, const_cast<uint8_t*>(rgb.data.data())), bgr;
  cv::cvtColor(m, bgr, cv::COLOR_RGB2BGR);
  const std::string tmp = path + ".tmp.png";
  // Fast compression: the monitor writes these while it keeps up with the cameras.
  MUGEN_CHECK(cv::imwrite(tmp, bgr, {cv::IMWRITE_PNG_COMPRESSION, 1}), tmp, "could not write the PNG");
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  MUGEN_CHECK(!ec, path, "rename: " << ec.message());
}

}  // namespace mugen::capture::monitor
