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

// When a dequeued buffer was captured, on the steady clock (CLOCK_MONOTONIC, which is what
// std::chrono::steady_clock reads on Linux). The driver's timestamp when its flags say it is on
// the monotonic clock and it is plausible (not in the future, at most 1 s old): it does not carry
// the grab thread's scheduling delay, which software sync would otherwise read as lateness.
// Otherwise `now_steady_s`, the moment the buffer was dequeued.
double hostTime(uint32_t buffer_flags, int64_t stamp_sec, int64_t stamp_usec, double now_steady_s);

}  // namespace mugen::capture::v4l2
