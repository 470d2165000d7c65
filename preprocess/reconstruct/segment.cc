#include "preprocess/reconstruct/segment.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <memory>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/fileio.h"

namespace mugen::reconstruct {
namespace {

cv::Mat wrap(const Mask& m) {
  return cv::Mat(m.height, m.width, CV_8UC1, const_cast<uint8_t*>(m.data.data()));
}

cv::Mat wrapRgb(const Image& img) {
  return cv::Mat(img.height, img.width, CV_8UC3, const_cast<uint8_t*>(img.data.data()));
}

void checkRgb(const Image& img, const std::string& where, const char* what) {
  MUGEN_CHECK(img.format == PixelFormat::kRgb8, where,
              what << " must be RGB8 here, is " << pixelFormatName(img.format));
  MUGEN_CHECK(img.width > 0 && img.height > 0 && img.data.size() == img.expectedSize(), where,
              what << " has " << img.data.size() << " bytes for " << img.width << "x"
                   << img.height << " RGB8 (" << img.expectedSize() << " expected)");
}

// The box-blurred plate, computed once: a take segments every frame against the same plates.
// Entries are matched byte for byte (a few per rig), so a different plate never hits; the
// cached image is shared and only read.
cv::Mat blurredPlate(const Image& plate, const cv::Size& k) {
  struct Entry {
    cv::Size k;
    std::vector<uint8_t> bytes;
    cv::Mat blurred;
  };
  static std::mutex mutex;
  static std::deque<std::shared_ptr<const Entry>> cache;
  constexpr size_t kEntries = 16;
  {
    const std::lock_guard<std::mutex> lock(mutex);
    for (const auto& e : cache)
      if (e->k == k && e->bytes == plate.data) return e->blurred;
  }
  auto e = std::make_shared<Entry>();
  e->k = k;
  e->bytes = plate.data;
  cv::blur(wrapRgb(plate), e->blurred, k);
  const std::lock_guard<std::mutex> lock(mutex);
  cache.push_back(e);
  if (cache.size() > kEntries) cache.pop_front();
  return e->blurred;
}

cv::Mat disc(int radius) {
  return cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * radius + 1, 2 * radius + 1));
}

// The plate test for every pixel of the (blurred) image against the (blurred) plate. Most
// pixels are the plate within noise: an exact integer test of the squared byte difference, which
// vectorises, settles those well below the noise floor, and only the rest take the float test
// (so the mask is that of the float test everywhere).
void compareWithPlate(const cv::Mat& imgf, const cv::Mat& bgf, const SegmentParams& p, Mask* mask) {
  const float noise = static_cast<float>(p.noise_floor);
  // Float rounding moves the scaled squared difference by far less than 0.1 % near the floor.
  const int32_t settled =
      static_cast<int32_t>(std::floor(double(noise * noise) * 255.0 * 255.0 * 0.999)) - 1;
  constexpr float kScale = 1.0f / 255.0f;
  std::vector<int32_t> diff(static_cast<size_t>(mask->width));
  for (int y = 0; y < mask->height; ++y) {
    const uint8_t* a = imgf.ptr<uint8_t>(y);
    const uint8_t* b = bgf.ptr<uint8_t>(y);
    uint8_t* out = mask->data.data() + static_cast<size_t>(y) * mask->width;
    int32_t* d = diff.data();
    for (int x = 0; x < mask->width; ++x) {
      const int32_t d0 = int32_t(a[3 * x]) - b[3 * x], d1 = int32_t(a[3 * x + 1]) - b[3 * x + 1],
                    d2 = int32_t(a[3 * x + 2]) - b[3 * x + 2];
      d[x] = d0 * d0 + d1 * d1 + d2 * d2;
    }
    for (int x = 0; x < mask->width; ++x) {
      if (d[x] <= settled) {
        out[x] = 0;
        continue;
      }
      const uint8_t* ax = a + 3 * x;
      const uint8_t* bx = b + 3 * x;
      const float I[3] = {ax[0] * kScale, ax[1] * kScale, ax[2] * kScale};
      const float B[3] = {bx[0] * kScale, bx[1] * kScale, bx[2] * kScale};
      out[x] = differsFromPlate(I, B, p) ? 255 : 0;
    }
  }
}

}  // namespace

size_t Mask::count() const {
  size_t n = 0;
  for (uint8_t v : data) n += v != 0;
  return n;
}

double maskIoU(const Mask& a, const Mask& b) {
  MUGEN_CHECK(a.width == b.width && a.height == b.height, "maskIoU",
              "sizes differ: " << a.width << "x" << a.height << " and " << b.width << "x"
                               << b.height);
  size_t inter = 0, uni = 0;
  for (size_t i = 0; i < a.data.size(); ++i) {
    const bool x = a.data[i] != 0, y = b.data[i] != 0;
    inter += x && y;
    uni += x || y;
  }
  return uni == 0 ? 1.0 : static_cast<double>(inter) / static_cast<double>(uni);
}

void writeMaskPng(const std::string& path, const Mask& mask) {
  std::vector<uint8_t> png;
  MUGEN_CHECK(cv::imencode(".png", wrap(mask), png), path, "PNG encoding failed");
  writeFileAtomic(path, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
}

Mask readMaskPng(const std::string& path) {
  const std::vector<uint8_t> bytes = readFileBytes(path);
  cv::Mat m = cv::imdecode(bytes, cv::IMREAD_GRAYSCALE);
  MUGEN_CHECK(!m.empty(), path, "not a readable image");
  Mask out(m.cols, m.rows);
  for (int y = 0; y < m.rows; ++y)
    for (int x = 0; x < m.cols; ++x)
      out.data[static_cast<size_t>(y) * m.cols + x] = m.at<uint8_t>(y, x) >= 128 ? 255 : 0;
  return out;
}

bool differsFromPlate(const float I[3], const float B[3], const SegmentParams& p) {
  const float d0 = I[0] - B[0], d1 = I[1] - B[1], d2 = I[2] - B[2];
  const float d2sum = d0 * d0 + d1 * d1 + d2 * d2;
  const float noise = static_cast<float>(p.noise_floor);
  if (d2sum <= noise * noise) return false;
  const float bb = B[0] * B[0] + B[1] * B[1] + B[2] * B[2];
  const float nb = std::sqrt(bb);
  const float dark = static_cast<float>(p.dark_floor);
  if (nb < dark) {
    // A plate this dark has no usable chroma and no shadow can darken it further: only
    // something visibly brighter stands out.
    const float ni = std::sqrt(I[0] * I[0] + I[1] * I[1] + I[2] * I[2]);
    return ni - nb > noise;
  }
  // Brightness distortion: how far along the plate's colour the pixel lies. Shadows scale the
  // plate down, highlights up; both keep its chroma.
  const float alpha = (I[0] * B[0] + I[1] * B[1] + I[2] * B[2]) / bb;
  if (alpha < p.shadow_min || alpha > p.highlight_max) return true;
  // Chromaticity distortion: distance from the plate's colour line, relative to brightness,
  // i.e. the sine of the angle between the two colours; independent of illumination strength.
  const float c0 = I[0] - alpha * B[0], c1 = I[1] - alpha * B[1], c2 = I[2] - alpha * B[2];
  const float cd = std::sqrt(c0 * c0 + c1 * c1 + c2 * c2);
  const float denom = std::max(alpha * nb, dark);
  return cd / denom > p.chroma_threshold;
}

void cleanMask(Mask* mask, const SegmentParams& p, SegmentStats* stats) {
  // Everything happens within the foreground's bounding box grown by what the morphology can
  // spread (and a pixel): beyond it the mask is background before and after, so working there
  // gives the whole image's result for the box's area.
  cv::Mat full = wrap(*mask);
  int margin = 2;
  for (const MorphologyStep& s : p.morphology) margin += std::max(0, s.px);
  cv::Rect box = cv::boundingRect(full);
  if (box.area() == 0) {
    if (stats) stats->foreground_px = 0;
    return;
  }
  box = cv::Rect(box.x - margin, box.y - margin, box.width + 2 * margin, box.height + 2 * margin) &
        cv::Rect(0, 0, full.cols, full.rows);
  const cv::Mat roi = full(box);
  cv::Mat m = roi;
  for (const MorphologyStep& s : p.morphology) {
    if (s.px <= 0) continue;
    const cv::Mat k = disc(s.px);
    switch (s.op) {
      case MorphologyStep::Op::kOpen: cv::morphologyEx(m, m, cv::MORPH_OPEN, k); break;
      case MorphologyStep::Op::kClose:
        // Closing near the image border must not treat outside pixels as background.
        cv::morphologyEx(m, m, cv::MORPH_CLOSE, k, cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
        break;
      case MorphologyStep::Op::kDilate: cv::dilate(m, m, k); break;
      case MorphologyStep::Op::kErode:
        cv::erode(m, m, k, cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
        break;
    }
  }
  if (p.min_component_px > 0 || p.min_component_fraction > 0) {
    cv::Mat labels, comp_stats, centroids;
    const int n = cv::connectedComponentsWithStats(m, labels, comp_stats, centroids, 8, CV_32S);
    int largest = 0;
    for (int i = 1; i < n; ++i) largest = std::max(largest, comp_stats.at<int>(i, cv::CC_STAT_AREA));
    const double keep_from =
        std::max<double>(p.min_component_px, p.min_component_fraction * largest);
    std::vector<uint8_t> keep(n, 1);
    for (int i = 1; i < n; ++i) {
      if (comp_stats.at<int>(i, cv::CC_STAT_AREA) < keep_from) {
        keep[i] = 0;
        if (stats) ++stats->components_dropped;
      }
    }
    for (int y = 0; y < m.rows; ++y) {
      const int* l = labels.ptr<int>(y);
      uint8_t* row = m.ptr<uint8_t>(y);
      for (int x = 0; x < m.cols; ++x)
        if (row[x] && !keep[l[x]]) row[x] = 0;
    }
  }
  if (p.fill_holes_px > 0) {
    cv::Mat inv = 255 - m;
    cv::Mat labels, comp_stats, centroids;
    // 4-connected background against 8-connected foreground: the two never cross each other.
    const int n = cv::connectedComponentsWithStats(inv, labels, comp_stats, centroids, 4, CV_32S);
    std::vector<uint8_t> fill(n, 0);
    for (int i = 1; i < n; ++i) {
      const int x = comp_stats.at<int>(i, cv::CC_STAT_LEFT), y = comp_stats.at<int>(i, cv::CC_STAT_TOP);
      const int w = comp_stats.at<int>(i, cv::CC_STAT_WIDTH), h = comp_stats.at<int>(i, cv::CC_STAT_HEIGHT);
      // The box's edge: background there reaches the image's border through the background
      // around the box (or is at the image's border itself).
      const bool touches_border = x == 0 || y == 0 || x + w == m.cols || y + h == m.rows;
      if (!touches_border && comp_stats.at<int>(i, cv::CC_STAT_AREA) <= p.fill_holes_px) {
        fill[i] = 1;
        if (stats) ++stats->holes_filled;
      }
    }
    for (int y = 0; y < m.rows; ++y) {
      const int* l = labels.ptr<int>(y);
      uint8_t* row = m.ptr<uint8_t>(y);
      for (int x = 0; x < m.cols; ++x)
        if (!row[x] && fill[l[x]]) row[x] = 255;
    }
  }
  // OpenCV wrote in place through the wrapper unless an operation reallocated.
  if (m.data != roi.data) m.copyTo(roi);
  if (stats) stats->foreground_px = mask->count();
}

Mask silhouetteFromMask(const Image& mask, int width, int height, const std::string& where,
                        SegmentStats* stats) {
  MUGEN_CHECK(mask.format == PixelFormat::kMono8 && mask.data.size() == mask.expectedSize(),
              where, "a silhouette mask must be 8-bit grey, is " << pixelFormatName(mask.format));
  MUGEN_CHECK(mask.width == width && mask.height == height, where,
              "mask is " << mask.width << "x" << mask.height << ", the image " << width << "x"
                         << height);
  Mask out(width, height);
  for (size_t i = 0; i < out.data.size(); ++i) out.data[i] = mask.data[i] >= 128 ? 255 : 0;
  if (stats) stats->foreground_px = out.count();
  return out;
}

Mask segment(const Image& image, const Image* plate, const SegmentParams& p,
             const std::string& where, SegmentStats* stats) {
  checkRgb(image, where, "image");
  MUGEN_CHECK(p.method != SegmentParams::Method::kMask, where,
              "segmentation method \"mask\" needs the take's own masks (import --camera "
              "NAME=...,mask=PATTERN); this camera has none");
  Mask mask(image.width, image.height);
  if (p.method == SegmentParams::Method::kThreshold) {
    const float t = static_cast<float>(p.threshold * 255.0);
    const uint8_t* px = image.data.data();
    for (size_t i = 0; i < mask.data.size(); ++i, px += 3) {
      const float luma = 0.299f * px[0] + 0.587f * px[1] + 0.114f * px[2];
      mask.data[i] = luma > t ? 255 : 0;
    }
  } else {
    MUGEN_CHECK(plate != nullptr, where, "no background plate (the take has none for this camera; "
                                         "use segmentation method \"threshold\" for a dark backdrop)");
    checkRgb(*plate, where, "background plate");
    MUGEN_CHECK(plate->width == image.width && plate->height == image.height, where,
                "background plate is " << plate->width << "x" << plate->height << ", image is "
                                       << image.width << "x" << image.height);
    cv::Mat img = wrapRgb(image), bg = wrapRgb(*plate);
    cv::Mat imgf, bgf;
    if (p.blur_px > 0) {
      const cv::Size k(2 * p.blur_px + 1, 2 * p.blur_px + 1);
      cv::blur(img, imgf, k);
      bgf = blurredPlate(*plate, k);
    } else {
      imgf = img;
      bgf = bg;
    }
    compareWithPlate(imgf, bgf, p, &mask);
  }
  cleanMask(&mask, p, stats);
  return mask;
}

}  // namespace mugen::reconstruct
