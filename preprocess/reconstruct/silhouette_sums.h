// Counts of silhouette pixels over image rectangles in O(1): a summed-area table over the
// silhouette's bounding box only (outside it every pixel is background), so building it costs
// the box's area, not the image's.
#pragma once

#include <algorithm>
#include <cstdint>
#include <iterator>
#include <vector>

#include "preprocess/reconstruct/mask.h"

namespace mugen::reconstruct {

class SilhouetteSums {
 public:
  SilhouetteSums() = default;
  explicit SilhouetteSums(const Mask& mask) {
    const int w = mask.width, h = mask.height;
    const uint8_t* data = mask.data.data();
    int x0 = w, x1 = -1, y0 = h, y1 = -1;
    auto set = [](uint8_t v) { return v != 0; };
    for (int y = 0; y < h; ++y) {
      const uint8_t* row = data + static_cast<size_t>(y) * w;
      const uint8_t* first = std::find_if(row, row + w, set);
      if (first == row + w) continue;
      const uint8_t* last =
          std::find_if(std::make_reverse_iterator(row + w), std::make_reverse_iterator(row), set)
              .base() - 1;
      x0 = std::min(x0, static_cast<int>(first - row));
      x1 = std::max(x1, static_cast<int>(last - row));
      y0 = std::min(y0, y), y1 = y;
    }
    x0_ = x0, y0_ = y0;
    w_ = x1 >= x0 ? x1 - x0 + 1 : 0;
    h_ = y1 >= y0 ? y1 - y0 + 1 : 0;
    const size_t stride = w_ + 1;
    sat_.assign(stride * (h_ + 1), 0);
    for (int y = 0; y < h_; ++y) {
      const uint8_t* row = data + static_cast<size_t>(y + y0_) * w + x0_;
      const uint32_t* above = sat_.data() + static_cast<size_t>(y) * stride;
      uint32_t* here = sat_.data() + static_cast<size_t>(y + 1) * stride;
      uint32_t run = 0;
      for (int x = 0; x < w_; ++x) {
        run += row[x] != 0;
        here[x + 1] = above[x + 1] + run;
      }
    }
  }

  // Silhouette pixels in the image rectangle [i0, i1] x [j0, j1] (inclusive, inside the image).
  uint32_t count(long i0, long i1, long j0, long j1) const {
    i0 = std::max<long>(i0 - x0_, 0), i1 = std::min<long>(i1 - x0_, w_ - 1);
    j0 = std::max<long>(j0 - y0_, 0), j1 = std::min<long>(j1 - y0_, h_ - 1);
    if (i0 > i1 || j0 > j1) return 0;
    const size_t stride = w_ + 1;
    return sat_[(j1 + 1) * stride + i1 + 1] - sat_[j0 * stride + i1 + 1] -
           sat_[(j1 + 1) * stride + i0] + sat_[j0 * stride + i0];
  }

 private:
  int x0_ = 0, y0_ = 0, w_ = 0, h_ = 0;  // the silhouette's bounding box
  std::vector<uint32_t> sat_;
};

}  // namespace mugen::reconstruct
