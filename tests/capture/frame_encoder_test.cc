// The recorder's compression stage: with time to spare every frame is encoded; when the writer
// cannot wait (deadline passed) the frames no worker has started are taken raw and counted,
// and none is lost either way.
#include "capture/recorder/frame_encoder.h"

#include <gtest/gtest.h>

#include <random>

#include "core/take_codec.h"

using namespace mugen;
using namespace mugen::capture;

namespace {

FrameSet bigSet(uint32_t index, size_t cameras) {
  FrameSet s;
  s.index = index;
  std::mt19937 rng(index);
  for (size_t c = 0; c < cameras; ++c) {
    CameraFrame f;
    f.image.width = 1024;
    f.image.height = 768;
    f.image.format = PixelFormat::kMono8;
    f.image.data.resize(1024 * 768);
    for (size_t i = 0; i < f.image.data.size(); ++i)
      f.image.data[i] = static_cast<uint8_t>((i % 1024) / 4 + (i / 1024) / 8 + (rng() & 7));
    s.frames.push_back(std::move(f));
  }
  return s;
}

// Every frame of a claimed set is either encoded (and decodes to its image) or a raw fallback.
size_t checkClaimed(const PendingSet& p) {
  size_t fallback = 0;
  for (size_t c = 0; c < p.set.frames.size(); ++c) {
    const EncodedFrame& e = p.encoded[c];
    const Image& img = p.set.frames[c]->image;
    if (e.encoding.codec == FrameCodec::kRaw) {
      fallback += e.raw_fallback;
      continue;
    }
    Image out{img.width, img.height, img.format, {}};
    decodeFramePayload(e.encoding.codec, e.encoding.filter, e.bytes.data(), e.bytes.size(), &out, "test");
    EXPECT_EQ(out.data, img.data) << "camera " << c;
  }
  return fallback;
}

}  // namespace

TEST(FrameEncoder, EncodesEveryFrameWhenItHasTime) {
  FrameEncoder enc(defaultFrameEncoding(), 2, 30.0);
  std::vector<std::shared_ptr<PendingSet>> sets;
  for (uint32_t s = 0; s < 3; ++s) sets.push_back(enc.submit(bigSet(s, 4)));
  for (auto& p : sets) {
    enc.claim(*p);
    EXPECT_EQ(checkClaimed(*p), 0u);
    for (const auto& e : p->encoded) EXPECT_NE(e.encoding.codec, FrameCodec::kRaw);
  }
  EXPECT_EQ(enc.encodedFrames(), 12u);
  EXPECT_EQ(enc.fallbackFrames(), 0u);
  EXPECT_LT(enc.storedBytes(), enc.rawBytes() / 2);
}

TEST(FrameEncoder, FallsBackToRawWhenTheDeadlineHasPassed) {
  // One worker, no patience: the writer claims at once and takes what was not started raw.
  FrameEncoder enc(defaultFrameEncoding(), 1, 0.0);
  std::vector<FrameSet> made;
  for (uint32_t s = 0; s < 4; ++s) made.push_back(bigSet(s, 4));  // made first: submitting is quick
  std::vector<std::shared_ptr<PendingSet>> sets;
  for (auto& s : made) sets.push_back(enc.submit(std::move(s)));
  for (auto& p : sets) enc.claim(*p);  // back to back, as a writer that is behind does
  size_t fallback = 0;
  for (auto& p : sets) fallback += checkClaimed(*p);
  EXPECT_GE(fallback, 8u) << "one worker cannot have encoded 16 large frames in no time";
  EXPECT_EQ(enc.fallbackFrames(), fallback);
  EXPECT_EQ(enc.encodedFrames() + fallback, 16u);  // each frame one or the other, none lost
}

TEST(FrameEncoder, RawCodecHasNoWorkersAndNoFallback) {
  FrameEncoder enc({}, 4, 0.1);
  EXPECT_FALSE(enc.enabled());
  auto p = enc.submit(bigSet(0, 2));
  enc.claim(*p);
  EXPECT_EQ(checkClaimed(*p), 0u);
  EXPECT_EQ(enc.fallbackFrames(), 0u);
}
