#include "preprocess/skeleton/picture.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <numeric>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/fileio.h"

namespace mugen::skeleton {
namespace {

// A view: image x along `right`, image y down along -Z, depth along `forward`.
struct View {
  Eigen::Vector3f right, forward;
};

void drawView(cv::Mat& img, const cv::Rect& area, const View& view, const Mesh& mesh,
              const Skeleton& s, const Eigen::AlignedBox3f& box, const PictureOptions& o) {
  const Eigen::Vector3f up(0, 0, 1);
  const float extent_x = std::max(1e-3f, std::abs((box.max() - box.min()).dot(view.right)));
  const float extent_z = std::max(1e-3f, box.max().z() - box.min().z());
  const float scale = std::min((area.width - 2.0f * o.margin_px) / extent_x,
                               (area.height - 2.0f * o.margin_px) / extent_z);
  const Eigen::Vector3f c = box.center();
  auto project = [&](const Eigen::Vector3f& p) {
    const Eigen::Vector3f d = p - c;
    return cv::Point2f(area.x + area.width * 0.5f + d.dot(view.right) * scale,
                       area.y + area.height * 0.5f - d.dot(up) * scale);
  };
  // Mesh: triangles far to near (painter's order), shaded by their facing of the viewer.
  std::vector<float> depth(mesh.triangles.size());
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    depth[t] = (mesh.positions[tri[0]] + mesh.positions[tri[1]] + mesh.positions[tri[2]]).dot(view.forward);
  }
  std::vector<size_t> order(mesh.triangles.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return depth[a] > depth[b]; });
  for (size_t t : order) {
    const auto& tri = mesh.triangles[t];
    const Eigen::Vector3f& a = mesh.positions[tri[0]];
    const Eigen::Vector3f& b = mesh.positions[tri[1]];
    const Eigen::Vector3f& d = mesh.positions[tri[2]];
    const Eigen::Vector3f n = (b - a).cross(d - a).normalized();
    const float facing = std::abs(n.dot(view.forward));
    const int grey = int(90 + 120 * facing);
    cv::Point pts[3];
    for (int k = 0; k < 3; ++k) {
      const cv::Point2f p = project(mesh.positions[tri[k]]);
      pts[k] = cv::Point(int(std::lround(p.x * 4)), int(std::lround(p.y * 4)));
    }
    cv::fillConvexPoly(img, pts, 3, cv::Scalar(grey, grey, grey), cv::LINE_AA, 2);
  }
  // Skeleton on top: each part its own colour, endpoints green, junctions red.
  static const cv::Scalar kColours[] = {{255, 128, 0},  {0, 200, 255}, {255, 0, 200}, {0, 255, 128},
                                        {255, 255, 0},  {128, 0, 255}, {0, 128, 255}, {200, 255, 0}};
  for (size_t i = 0; i < s.parts.size(); ++i) {
    std::vector<cv::Point> line;
    for (const auto& p : s.parts[i].points) {
      const cv::Point2f q = project(p);
      line.emplace_back(int(std::lround(q.x * 4)), int(std::lround(q.y * 4)));
    }
    cv::polylines(img, line, false, kColours[i % 8], 3, cv::LINE_AA, 2);
  }
  for (const auto& n : s.nodes) {
    const cv::Point2f q = project(n.position);
    const cv::Scalar col = n.kind == SkeletonNode::Kind::kEndpoint ? cv::Scalar(0, 220, 0)
                                                                   : cv::Scalar(0, 0, 255);
    cv::circle(img, cv::Point(int(q.x * 4), int(q.y * 4)), 4 * 5, col, cv::FILLED, cv::LINE_AA, 2);
  }
}

}  // namespace

std::vector<uint8_t> skeletonPicturePng(const Mesh& mesh, const Skeleton& s, const PictureOptions& o) {
  MUGEN_CHECK(o.view_height_px >= 32 && o.view_height_px <= 8192, "skeleton picture",
              "view height must be 32..8192 px, got " << o.view_height_px);
  Eigen::AlignedBox3f box;
  for (const auto& p : mesh.positions) box.extend(p);
  for (const auto& part : s.parts)
    for (const auto& p : part.points) box.extend(p);
  for (const auto& n : s.nodes) box.extend(n.position);
  if (box.isEmpty()) box = Eigen::AlignedBox3f(Eigen::Vector3f(-1, -1, 0), Eigen::Vector3f(1, 1, 2));
  const int h = o.view_height_px, w = h * 3 / 4;
  cv::Mat img(h, 2 * w, CV_8UC3, cv::Scalar(40, 40, 40));
  drawView(img, cv::Rect(0, 0, w, h), View{{1, 0, 0}, {0, 1, 0}}, mesh, s, box, o);
  drawView(img, cv::Rect(w, 0, w, h), View{{0, 1, 0}, {-1, 0, 0}}, mesh, s, box, o);
  std::vector<uint8_t> png;
  MUGEN_CHECK(cv::imencode(".png", img, png), "skeleton picture", "PNG encoding failed");
  return png;
}

void writeSkeletonPicture(const std::string& path, const Mesh& mesh, const Skeleton& s,
                          const PictureOptions& o) {
  const auto png = skeletonPicturePng(mesh, s, o);
  writeFileAtomic(path, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
}

}  // namespace mugen::skeleton
