#include "capture/aravis/test_pattern.h"

#include <arv.h>

#include <algorithm>
#include <atomic>
#include <cstring>

namespace mugen::capture::aravis {

namespace {
constexpr uint32_t kMagic = 0x5453474D;  // "MGST"
constexpr size_t kHeader = 24;            // magic, camera, frame, tick

struct PatternState {
  uint32_t camera;
  ArvFakeCamera* fake;
  std::atomic<uint64_t> next{0};
};

// The fake camera's thread sleeps until the next multiple of its frame period on the realtime
// clock and stamps the buffer when it gets to fill it, so a thread woken late on a busy host
// stamps its frame late, which no camera does: a camera stamps the exposure. Free-running,
// the exposure was the multiple the thread slept for (a thread a whole period late skipped it).
// Returns the exposure's tick (0 when triggered).
uint64_t stampExposure(ArvBuffer* buffer, ArvFakeCamera* fake) {
  guint32 trigger_mode = 1, period_us = 0;
  if (!arv_fake_camera_read_register(fake, ARV_FAKE_CAMERA_REGISTER_TRIGGER_MODE, &trigger_mode) ||
      trigger_mode != 0)
    return 0;  // triggered: the exposure answers a trigger, leave the fake's own stamp
  if (!arv_fake_camera_read_register(fake, ARV_FAKE_CAMERA_REGISTER_ACQUISITION_FRAME_PERIOD_US, &period_us) ||
      period_us == 0)
    return 0;
  const guint64 filled_ns = arv_buffer_get_timestamp(buffer);
  const guint64 period_ns = static_cast<guint64>(period_us) * 1000;
  arv_buffer_set_timestamp(buffer, filled_ns - filled_ns % period_ns);
  return filled_ns / period_ns;
}

void fillCallback(ArvBuffer* buffer, void* data, guint32, guint32, ArvPixelFormat) {
  auto* st = static_cast<PatternState*>(data);
  size_t size = 0;
  auto* p = static_cast<uint8_t*>(const_cast<void*>(arv_buffer_get_data(buffer, &size)));
  // With a custom fill callback Aravis reports size 0 here: the image region tells the size.
  const int w = arv_buffer_get_image_width(buffer);
  const int h = arv_buffer_get_image_height(buffer);
  const size_t bytes = static_cast<size_t>(w) * h *
                       ARV_PIXEL_FORMAT_BIT_PER_PIXEL(arv_buffer_get_image_pixel_format(buffer)) / 8;
  if (!p || bytes == 0) return;
  const uint64_t tick = stampExposure(buffer, st->fake);
  fillStamped(p, bytes, bytes / h, {st->camera, st->next.fetch_add(1), tick});
}
}  // namespace

void fillStamped(uint8_t* data, size_t size, size_t row_bytes, const Stamp& s) {
  const uint8_t base = static_cast<uint8_t>(37 * s.camera + 11 * s.frame);
  const size_t stride = row_bytes > 0 ? row_bytes : size;
  for (size_t row = 0; row * stride < size; ++row) {
    uint8_t* r = data + row * stride;
    const size_t n = std::min(stride, size - row * stride);
    const uint8_t rb = static_cast<uint8_t>(base + 3 * row);
    for (size_t x = 0; x < n; ++x) r[x] = static_cast<uint8_t>(rb + x);
  }
  if (size >= kHeader) {
    std::memcpy(data, &kMagic, 4);
    std::memcpy(data + 4, &s.camera, 4);
    std::memcpy(data + 8, &s.frame, 8);
    std::memcpy(data + 16, &s.tick, 8);
  }
}

std::string checkStamped(const Image& img, Stamp* stamp) {
  if (img.data.size() < kHeader) return "image too small for a stamp";
  uint32_t magic;
  std::memcpy(&magic, img.data.data(), 4);
  if (magic != kMagic) return "no stamp";
  std::memcpy(&stamp->camera, img.data.data() + 4, 4);
  std::memcpy(&stamp->frame, img.data.data() + 8, 8);
  std::memcpy(&stamp->tick, img.data.data() + 16, 8);
  const size_t row_bytes = static_cast<size_t>(img.width) * bytesPerPixel(img.format);
  if (row_bytes == 0) return "image has no rows";
  const uint8_t base = static_cast<uint8_t>(37 * stamp->camera + 11 * stamp->frame);
  // Row by row with a branch-free inner comparison (the integration test checks ~2 GB).
  const uint8_t* d = img.data.data();
  for (size_t row = 0; row * row_bytes < img.data.size(); ++row) {
    const size_t start = row * row_bytes, end = std::min(img.data.size(), start + row_bytes);
    const uint8_t rb = static_cast<uint8_t>(base + 3 * row);
    const size_t from = std::max<size_t>(start, kHeader);
    unsigned bad = 0;
    for (size_t i = from; i < end; ++i) bad |= static_cast<uint8_t>(d[i] ^ static_cast<uint8_t>(rb + (i - start)));
    if (!bad) continue;
    for (size_t i = from; i < end; ++i) {
      const uint8_t want = static_cast<uint8_t>(rb + (i - start));
      if (d[i] != want)
        return "byte " + std::to_string(i) + " is " + std::to_string(d[i]) + ", the stamp says " +
               std::to_string(want);
    }
  }
  return "";
}

void installStampPattern(void* fake_camera, uint32_t camera) {
  // Leaked on purpose: the fake camera may call back until the process ends.
  auto* cam = static_cast<ArvFakeCamera*>(fake_camera);
  auto* st = new PatternState{camera, cam};
  arv_fake_camera_set_fill_pattern(cam, fillCallback, st);

}

}  // namespace mugen::capture::aravis
