#include "capture/monitor/camera_view.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

namespace mugen::capture::monitor {

namespace {

bool isBayer(PixelFormat f) {
  return f == PixelFormat::kBayerRG8 || f == PixelFormat::kBayerGR8 || f == PixelFormat::kBayerGB8 ||
         f == PixelFormat::kBayerBG8;
}

// Colour (0 R, 1 G, 2 B) of mosaic position (x & 1, y & 1).
int bayerColour(PixelFormat f, int x, int y) {
  const int k = (y & 1) * 2 + (x & 1);
  switch (f) {
    case PixelFormat::kBayerRG8: return k == 0 ? 0 : k == 3 ? 2 : 1;
    case PixelFormat::kBayerGR8: return k == 1 ? 0 : k == 2 ? 2 : 1;
    case PixelFormat::kBayerGB8: return k == 2 ? 0 : k == 1 ? 2 : 1;
    default: return k == 3 ? 0 : k == 0 ? 2 : 1;  // BG
  }
}

// Row y as one 8-bit level per pixel: luma for RGB, the sample for mono and Bayer.
void levelRow(const Image& img, int y, std::vector<int>* out) {
  out->resize(img.width);
  const size_t row = static_cast<size_t>(y) * img.width;
  const uint8_t* d = img.data.data();
  switch (img.format) {
    case PixelFormat::kRgb8:
      for (int x = 0; x < img.width; ++x) {
        const uint8_t* p = d + 3 * (row + x);
        (*out)[x] = (p[0] + 2 * p[1] + p[2]) >> 2;
      }
      break;
    case PixelFormat::kMono16:
      for (int x = 0; x < img.width; ++x) (*out)[x] = d[2 * (row + x) + 1];
      break;
    default:
      for (int x = 0; x < img.width; ++x) (*out)[x] = d[row + x];
  }
}

}  // namespace

void reduceToRgb(const uint8_t* data, int img_width, int img_height, PixelFormat format, int scale, int* width,
                 int* height, std::vector<uint8_t>* rgb) {
  // The pixels as an Image in name only: the loops below read through `d`.
  struct {
    int width, height;
    PixelFormat format;
  } img{img_width, img_height, format};
  if (isBayer(img.format) && scale % 2 != 0) {
    Image copy;
    copy.width = img_width;
    copy.height = img_height;
    copy.format = format;
    copy.data.assign(data, data + copy.expectedSize());
    reduceToRgb(toRgb8(copy), scale, width, height, rgb);
    return;
  }
  const int s = std::max(1, scale), w = img.width / s, h = img.height / s;
  *width = w;
  *height = h;
  rgb->assign(static_cast<size_t>(w) * h * 3, 0);
  const uint8_t* d = data;
  if ((img.format == PixelFormat::kMono8 || img.format == PixelFormat::kRgb8) && s <= 256) {
    // The common case, row sums first: a frame reduces in one pass over its bytes.
    const int ch = img.format == PixelFormat::kRgb8 ? 3 : 1;
    const int wide = w * s * ch;  // the columns the reduced image covers
    // Column sums of s rows fit 16 bits (s <= 256), eight to an SSE register.
    std::vector<uint16_t> col(static_cast<size_t>(wide));
    // Dividing by s^2 as a multiply: floor(x * m / 2^32) = floor(x / n) while x * (m n - 2^32)
    // < 2^32, which holds for every block sum (at most 255 n) while n < 4104.
    const uint32_t n = static_cast<uint32_t>(s * s);
    const uint64_t m = ((uint64_t{1} << 32) + n - 1) / n;
    auto mean = [&](uint32_t x) { return static_cast<uint8_t>(n < 4096 ? (x * m) >> 32 : x / n); };
    for (int v = 0; v < h; ++v) {
      // Column sums over the block's rows (vectorizes), then sums over each block's columns.
      std::fill(col.begin(), col.end(), 0);
      for (int yy = v * s; yy < v * s + s; ++yy) {
        const uint8_t* row = d + static_cast<size_t>(yy) * img.width * ch;
        for (int x = 0; x < wide; ++x) col[x] = static_cast<uint16_t>(col[x] + row[x]);
      }
      uint8_t* o = rgb->data() + static_cast<size_t>(v) * w * 3;
      if (ch == 1) {
        for (int u = 0; u < w; ++u) {
          uint32_t sum = 0;
          for (int k = 0; k < s; ++k) sum += col[u * s + k];
          o[3 * u] = o[3 * u + 1] = o[3 * u + 2] = mean(sum);
        }
      } else {
        for (int u = 0; u < w; ++u)
          for (int c = 0; c < 3; ++c) {
            uint32_t sum = 0;
            for (int k = 0; k < s; ++k) sum += col[(u * s + k) * 3 + c];
            o[3 * u + c] = mean(sum);
          }
      }
    }
    return;
  }
  const bool bayer = isBayer(img.format);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      int sum[3] = {0, 0, 0}, cnt[3] = {0, 0, 0};
      for (int yy = v * s; yy < v * s + s; ++yy) {
        const size_t row = static_cast<size_t>(yy) * img.width;
        for (int xx = u * s; xx < u * s + s; ++xx) {
          const size_t i = row + xx;
          if (img.format == PixelFormat::kRgb8) {
            for (int c = 0; c < 3; ++c) sum[c] += d[3 * i + c];
            cnt[0] = cnt[1] = ++cnt[2];
          } else if (bayer) {
            const int c = bayerColour(img.format, xx, yy);
            sum[c] += d[i];
            ++cnt[c];
          } else {
            const int l = img.format == PixelFormat::kMono16 ? d[2 * i + 1] : d[i];
            sum[0] += l;
            cnt[0] = cnt[1] = ++cnt[2];
            sum[1] = sum[2] = sum[0];
          }
        }
      }
      uint8_t* o = rgb->data() + 3 * (static_cast<size_t>(v) * w + u);
      for (int c = 0; c < 3; ++c) o[c] = static_cast<uint8_t>(cnt[c] ? sum[c] / cnt[c] : 0);
    }
}

void updateView(const Image& img, const ViewThresholds& t, CameraView* v, bool measure) {
  reduceToRgb(img, v->scale, &v->width, &v->height, &v->rgb);
  if (!measure) return;
  // Exposure and focus on every eighth row at full resolution; Bayer's Laplacian steps two
  // pixels so it stays within one colour.
  const int d = isBayer(img.format) ? 2 : 1;
  std::vector<int> up, mid, down;
  double sum = 0, lap = 0;
  uint64_t n = 0, clipped = 0, nl = 0;
  for (int y = d; y + d < img.height; y += 8) {
    levelRow(img, y - d, &up);
    levelRow(img, y, &mid);
    levelRow(img, y + d, &down);
    for (int x = 0; x < img.width; ++x) {
      sum += mid[x];
      clipped += mid[x] >= 250;
      ++n;
      if (x >= d && x + d < img.width) {
        lap += std::abs(4 * mid[x] - mid[x - d] - mid[x + d] - up[x] - down[x]);
        ++nl;
      }
    }
  }
  v->mean = n ? sum / n : 0;
  v->clipped = n ? static_cast<double>(clipped) / n : 0;
  v->sharpness = nl ? lap / nl : 0;
  v->warnings.clear();
  char buf[64];
  if (v->clipped > t.clipped_share) {
    std::snprintf(buf, sizeof buf, "clipped %.0f%%", 100 * v->clipped);
    v->warnings.push_back(buf);
  }
  if (v->mean < t.dark_mean) {
    std::snprintf(buf, sizeof buf, "dark (mean %.0f)", v->mean);
    v->warnings.push_back(buf);
  }
  if (v->sharpness < t.min_sharpness) {
    std::snprintf(buf, sizeof buf, "soft focus (%.1f)", v->sharpness);
    v->warnings.push_back(buf);
  }
}

void setPlate(const Image& plate, CameraView* v) {
  int w = 0, h = 0;
  reduceToRgb(plate, v->scale, &w, &h, &v->plate_rgb);
  if (v->width && (w != v->width || h != v->height)) v->plate_rgb.clear();  // another size: unusable
}

void segmentView(const ViewThresholds& t, CameraView* v) {
  const size_t n = static_cast<size_t>(v->width) * v->height;
  if (v->plate_rgb.size() != 3 * n || v->rgb.size() != 3 * n) {
    v->mask.clear();
    v->silhouette_share = 0;
    return;
  }
  std::vector<uint8_t> raw(n);
  for (size_t i = 0; i < n; ++i) {
    int diff = 0;
    for (int c = 0; c < 3; ++c) diff = std::max(diff, std::abs(v->rgb[3 * i + c] - v->plate_rgb[3 * i + c]));
    raw[i] = diff > t.silhouette_diff;
  }
  // Remove isolated pixels (noise) and fill isolated holes: the majority of the 3x3 block
  // (of the cells inside the image), from horizontal sums of three.
  const int w = v->width, h = v->height;
  std::vector<uint8_t> row3(n);
  for (int y = 0; y < h; ++y) {
    const uint8_t* r = raw.data() + static_cast<size_t>(y) * w;
    uint8_t* o = row3.data() + static_cast<size_t>(y) * w;
    for (int x = 0; x < w; ++x) o[x] = static_cast<uint8_t>(r[x] + (x > 0 ? r[x - 1] : 0) + (x + 1 < w ? r[x + 1] : 0));
  }
  v->mask.assign(n, 0);
  size_t on = 0;
  for (int y = 0; y < h; ++y) {
    const int rows = 1 + (y > 0) + (y + 1 < h);
    const uint8_t* a = row3.data() + static_cast<size_t>(y > 0 ? y - 1 : y) * w;
    const uint8_t* b = row3.data() + static_cast<size_t>(y) * w;
    const uint8_t* c = row3.data() + static_cast<size_t>(y + 1 < h ? y + 1 : y) * w;
    uint8_t* o = v->mask.data() + static_cast<size_t>(y) * w;
    for (int x = 0; x < w; ++x) {
      const int votes = b[x] + (y > 0 ? a[x] : 0) + (y + 1 < h ? c[x] : 0);
      const int cells = rows * (1 + (x > 0) + (x + 1 < w));
      o[x] = 2 * votes > cells;
      on += o[x];
    }
  }
  v->silhouette_share = n ? static_cast<double>(on) / n : 0;
}

}  // namespace mugen::capture::monitor
