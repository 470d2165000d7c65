#include "capture/studio/board_render.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace mugen::studio {

namespace {

constexpr int kMiss = -1, kBack = -2, kMargin = -3;

// What one ray hits, with the board's frame and look precomputed per draw.
struct BoardHit {
  Eigen::Matrix3d board_from_cam;
  Eigen::Vector3d t_board;  // board_from_cam translation
  Eigen::Vector3d normal_cam;
  double n_dot_t = 0;
  bool front = true;
  Eigen::AlignedBox2d extent, squares;
  double square = 1;
  int cols = 0, rows = 0;
  double v_white = 0, v_black = 0, v_back = 0;

  int classify(const Eigen::Vector2f& ray) const {
    const Eigen::Vector3d d(ray.x(), ray.y(), 1.0);
    const double den = normal_cam.dot(d);
    if (den == 0) return kMiss;
    const double s = n_dot_t / den;  // the camera-frame plane n.(p - t) = 0 along s * d
    if (!(s > 0)) return kMiss;
    const Eigen::Vector3d b = board_from_cam * (s * d) + t_board;
    const Eigen::Vector2d q(b.x(), b.y());
    if (!extent.contains(q)) return kMiss;
    if (!front) return kBack;
    if (!squares.contains(q)) return kMargin;
    const int i = std::clamp(static_cast<int>(std::floor(q.x() / square)), -1, cols - 1);
    const int j = std::clamp(static_cast<int>(std::floor(q.y() / square)), -1, rows - 1);
    return (j + 1) * (cols + 1) + (i + 1);
  }
  double value(int code) const {
    if (code == kBack) return v_back;
    if (code == kMargin) return v_white;
    const int i = code % (cols + 1) - 1, j = code / (cols + 1) - 1;
    return calib::BoardSpec::squareIsBlack(i, j) ? v_black : v_white;
  }
};

}  // namespace

BoardRenderer::BoardRenderer(const Camera& camera) : cam_(camera) {
  camera.validate("camera " + camera.name);
  const int gw = cam_.width + 1, gh = cam_.height + 1;
  rays_.resize(static_cast<size_t>(gw) * gh);
  tbb::parallel_for(0, gh, [&](int v) {
    for (int u = 0; u < gw; ++u) {
      const Eigen::Vector2d d((u - 0.5 - cam_.cx) / cam_.fx, (v - 0.5 - cam_.cy) / cam_.fy);
      rays_[static_cast<size_t>(v) * gw + u] = cam_.undistort(d).cast<float>();
    }
  });
}

void BoardRenderer::draw(const calib::BoardSpec& board, const Eigen::Isometry3d& world_from_board,
                         Image& image, int supersample, const BoardLook& look) const {
  board.validate("board " + board.text());
  MUGEN_CHECK(image.width == cam_.width && image.height == cam_.height &&
                  image.format == PixelFormat::kRgb8 && image.data.size() == image.expectedSize(),
              "camera " + cam_.name,
              "board drawn into a " << image.width << "x" << image.height
                                    << " image; the camera is " << cam_.width << "x" << cam_.height
                                    << " RGB8");
  MUGEN_CHECK(supersample >= 1 && supersample <= 32, "board renderer",
              "supersample " << supersample << " not in 1..32");
  const Eigen::Isometry3d cam_from_board = cam_.cam_from_world * world_from_board;
  BoardHit hit;
  hit.board_from_cam = cam_from_board.linear().transpose();
  hit.t_board = -(hit.board_from_cam * cam_from_board.translation());
  hit.normal_cam = cam_from_board.linear().col(2);
  hit.n_dot_t = hit.normal_cam.dot(cam_from_board.translation());
  // The camera centre is on the printed side when it lies at negative board z.
  hit.front = hit.t_board.z() < 0;
  hit.extent = board.extent();
  hit.squares = board.squaresExtent();
  hit.square = board.square_m;
  hit.cols = board.cols;
  hit.rows = board.rows;
  const Eigen::Vector3d centre =
      cam_from_board * Eigen::Vector3d(hit.extent.center().x(), hit.extent.center().y(), 0);
  const double cosv = std::abs(hit.normal_cam.dot(centre.normalized()));
  const double light = look.ambient + (1 - look.ambient) * cosv;
  hit.v_white = 255 * look.white * light;
  hit.v_black = 255 * look.black * light;
  hit.v_back = 255 * look.back * light;

  // Pixels the board may cover: its outline projected, padded; everything if it reaches
  // behind the camera.
  int x0 = 0, y0 = 0, x1 = cam_.width - 1, y1 = cam_.height - 1;
  {
    Eigen::AlignedBox2d box;
    bool behind = false;
    const Eigen::Vector2d lo = hit.extent.min(), hi = hit.extent.max();
    const int n = 64;
    for (int k = 0; k <= n && !behind; ++k) {
      const double a = static_cast<double>(k) / n;
      const Eigen::Vector2d e[4] = {{lo.x() + a * (hi.x() - lo.x()), lo.y()},
                                    {lo.x() + a * (hi.x() - lo.x()), hi.y()},
                                    {lo.x(), lo.y() + a * (hi.y() - lo.y())},
                                    {hi.x(), lo.y() + a * (hi.y() - lo.y())}};
      for (const auto& q : e) {
        const Eigen::Vector3d pc = cam_from_board * Eigen::Vector3d(q.x(), q.y(), 0);
        if (pc.z() < 1e-3) {
          behind = true;
          break;
        }
        const Eigen::Vector2d dd = cam_.distort(pc.head<2>() / pc.z());
        box.extend(Eigen::Vector2d(cam_.fx * dd.x() + cam_.cx, cam_.fy * dd.y() + cam_.cy));
      }
    }
    if (!behind) {
      x0 = std::max(0, static_cast<int>(std::floor(box.min().x())) - 2);
      y0 = std::max(0, static_cast<int>(std::floor(box.min().y())) - 2);
      x1 = std::min(cam_.width - 1, static_cast<int>(std::ceil(box.max().x())) + 2);
      y1 = std::min(cam_.height - 1, static_cast<int>(std::ceil(box.max().y())) + 2);
      if (x0 > x1 || y0 > y1) return;  // off the picture
    }
  }
  const int gw = cam_.width + 1;
  const int bw = x1 - x0 + 2, bh = y1 - y0 + 2;  // corner grid of the box
  std::vector<int> codes(static_cast<size_t>(bw) * bh);
  tbb::parallel_for(0, bh, [&](int j) {
    for (int i = 0; i < bw; ++i)
      codes[static_cast<size_t>(j) * bw + i] =
          hit.classify(rays_[static_cast<size_t>(y0 + j) * gw + x0 + i]);
  });
  const int ss = supersample;
  tbb::parallel_for(y0, y1 + 1, [&](int y) {
    for (int x = x0; x <= x1; ++x) {
      const size_t ci = static_cast<size_t>(y - y0) * bw + (x - x0);
      const int c00 = codes[ci], c10 = codes[ci + 1], c01 = codes[ci + bw], c11 = codes[ci + bw + 1];
      uint8_t* px = &image.data[(static_cast<size_t>(y) * cam_.width + x) * 3];
      if (c00 == c10 && c00 == c01 && c00 == c11) {
        if (c00 == kMiss) continue;
        const auto v = static_cast<uint8_t>(std::clamp(std::lround(hit.value(c00)), 0L, 255L));
        px[0] = px[1] = px[2] = v;
        continue;
      }
      const size_t g = static_cast<size_t>(y) * gw + x;
      const Eigen::Vector2f r00 = rays_[g], r10 = rays_[g + 1], r01 = rays_[g + gw],
                            r11 = rays_[g + gw + 1];
      double sum = 0;
      int misses = 0;
      for (int sj = 0; sj < ss; ++sj)
        for (int si = 0; si < ss; ++si) {
          const float a = (si + 0.5f) / ss, b = (sj + 0.5f) / ss;
          const Eigen::Vector2f r =
              (1 - a) * (1 - b) * r00 + a * (1 - b) * r10 + (1 - a) * b * r01 + a * b * r11;
          const int code = hit.classify(r);
          if (code == kMiss)
            ++misses;
          else
            sum += hit.value(code);
        }
      const double n = ss * ss;
      for (int ch = 0; ch < 3; ++ch)
        px[ch] = static_cast<uint8_t>(
            std::clamp(std::lround((sum + misses * static_cast<double>(px[ch])) / n), 0L, 255L));
    }
  });
}

void addSensorNoise(Image& image, double sigma, uint64_t seed) {
  if (sigma <= 0) return;
  // One generator per row (splitmix64 seeded by row), Box-Muller pairs: the same picture for a
  // seed whatever the thread count.
  const size_t row = image.data.size() / std::max(1, image.height);
  tbb::parallel_for(0, image.height, [&](int y) {
    uint64_t state = seed ^ (0x9e3779b97f4a7c15ull * (static_cast<uint64_t>(y) + 1));
    auto next = [&state] {
      uint64_t z = (state += 0x9e3779b97f4a7c15ull);
      z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
      z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
      z ^= z >> 31;
      return (static_cast<double>(z >> 11) + 0.5) * (1.0 / 9007199254740992.0);
    };
    uint8_t* p = image.data.data() + static_cast<size_t>(y) * row;
    for (size_t i = 0; i < row; i += 2) {
      const double r = sigma * std::sqrt(-2 * std::log(next())), a = 2 * M_PI * next();
      p[i] = static_cast<uint8_t>(std::clamp(std::lround(p[i] + r * std::cos(a)), 0L, 255L));
      if (i + 1 < row)
        p[i + 1] = static_cast<uint8_t>(std::clamp(std::lround(p[i + 1] + r * std::sin(a)), 0L, 255L));
    }
  });
}

}  // namespace mugen::studio
