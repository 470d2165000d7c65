// V4L2 wire formats to RGB8. The V4L2 backend and the tests (fed recorded buffers) go through
// this one function, so what the tests check is what the cameras get.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "core/image.h"

namespace mugen::capture::v4l2 {

enum class WireFormat { kYuyv, kMjpeg };

// Throws mugen::Error naming `where` (camera and frame) when the buffer is short or undecodable.
Image toRgb(WireFormat format, const uint8_t* data, size_t size, int width, int height,
            const std::string& where);

}  // namespace mugen::capture::v4l2
