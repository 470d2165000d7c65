// A fill pattern for Aravis fake cameras that makes every recorded pixel checkable: the first
// 24 bytes carry a magic, the camera id, the frame number and the exposure's tick; every other
// byte is a function of its position, the camera and the frame. Tests and the benchmark verify
// recordings with it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "core/image.h"

namespace mugen::capture::aravis {

struct Stamp {
  uint32_t camera = 0;
  uint64_t frame = 0;  // frames the camera produced before this one
  // Free-running fakes: the exposure's index on the realtime clock (timestamp / frame period),
  // the same for every fake of one rate at one moment; a fake whose thread woke a whole period
  // late skips a tick (frame runs on, tick jumps). 0 when triggered.
  uint64_t tick = 0;
};

void fillStamped(uint8_t* data, size_t size, size_t row_bytes, const Stamp& s);
// Reads the stamp and checks every byte; returns "" when the image is exactly what
// fillStamped(camera, frame) produced, else why not.
std::string checkStamped(const Image& img, Stamp* stamp);

// Installs the pattern on an in-process fake camera (ArvFakeCamera*), stamping `camera`.
// Frames are numbered from 0 in the order the fake camera produces them. Free-running, each
// buffer's timestamp is its exposure (the period's multiple the fake's thread slept for), not
// the moment the thread got round to filling it.
void installStampPattern(void* arv_fake_camera, uint32_t camera);

}  // namespace mugen::capture::aravis
