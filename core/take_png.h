// Background plates as PNG (TAKE_DIR/background/<cam>.png): 1-byte formats (mono, raw Bayer)
// as 8-bit grey, Mono16 as 16-bit grey, RGB8 as colour. The plate keeps the camera's own pixel
// format. OpenCV stays inside take_png.cc.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/take.h"

namespace mugen::take_detail {

std::string encodePlatePng(const Image& img, const std::string& where);
// Decodes a plate for `camera`, checking its size and bit depth; `where` names it in errors.
Image decodePlatePng(const std::vector<uint8_t>& bytes, const TakeCamera& camera, const std::string& where);

}  // namespace mugen::take_detail
