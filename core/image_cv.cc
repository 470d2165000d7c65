#include "core/image_cv.h"

#include <algorithm>

#include "core/error.h"

namespace mugen {

Image imageFromMat(const cv::Mat& m, PixelFormat format) {
  MUGEN_CHECK(m.dims == 2 && static_cast<int>(m.elemSize()) == bytesPerPixel(format), "image copy",
              "a " << m.cols << "x" << m.rows << " matrix of " << m.elemSize() << "-byte pixels is not "
                   << pixelFormatName(format));
  Image img;
  img.width = m.cols;
  img.height = m.rows;
  img.format = format;
  img.data.resize(img.expectedSize());
  const size_t row = static_cast<size_t>(m.cols) * m.elemSize();
  for (int y = 0; y < m.rows; ++y) std::copy_n(m.ptr<uint8_t>(y), row, img.data.data() + y * row);
  return img;
}

}  // namespace mugen
