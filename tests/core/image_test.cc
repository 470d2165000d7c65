#include "core/image.h"

#include <gtest/gtest.h>

#include <array>
#include <cstdlib>

#include "core/error.h"

namespace mugen {
namespace {

TEST(PixelFormat, GenICamNamesRoundTrip) {
  const std::array<std::pair<PixelFormat, const char*>, 7> all = {{
      {PixelFormat::kRgb8, "RGB8"},
      {PixelFormat::kMono8, "Mono8"},
      {PixelFormat::kMono16, "Mono16"},
      {PixelFormat::kBayerRG8, "BayerRG8"},
      {PixelFormat::kBayerGR8, "BayerGR8"},
      {PixelFormat::kBayerGB8, "BayerGB8"},
      {PixelFormat::kBayerBG8, "BayerBG8"},
  }};
  for (const auto& [f, name] : all) {
    EXPECT_STREQ(pixelFormatName(f), name);
    PixelFormat back = PixelFormat::kMono16;
    ASSERT_TRUE(parsePixelFormat(name, &back)) << name;
    EXPECT_EQ(back, f);
  }
  EXPECT_EQ(bytesPerPixel(PixelFormat::kRgb8), 3);
  EXPECT_EQ(bytesPerPixel(PixelFormat::kMono16), 2);
  EXPECT_EQ(bytesPerPixel(PixelFormat::kBayerGB8), 1);
  PixelFormat f;
  EXPECT_FALSE(parsePixelFormat("YUV422_8", &f));
  EXPECT_FALSE(parsePixelFormat("bayerrg8", &f));  // GenICam names are case-sensitive
  EXPECT_STREQ(pixelFormatName(static_cast<PixelFormat>(99)), "unknown");
  EXPECT_EQ(bytesPerPixel(static_cast<PixelFormat>(99)), 0);
}

TEST(ToRgb8, MonoIsReplicatedAndMono16KeepsTheHighByte) {
  Image m{3, 2, PixelFormat::kMono8, {0, 10, 20, 30, 40, 255}};
  const Image rgb = toRgb8(m);
  EXPECT_EQ(rgb.format, PixelFormat::kRgb8);
  ASSERT_EQ(rgb.data.size(), 18u);
  for (int i = 0; i < 6; ++i)
    for (int c = 0; c < 3; ++c) EXPECT_EQ(rgb.data[3 * i + c], m.data[i]);

  // Little-endian 16-bit: 0x1234 is stored 34 12 and becomes 0x12.
  Image w{2, 1, PixelFormat::kMono16, {0x34, 0x12, 0xff, 0xfe}};
  const Image rgb16 = toRgb8(w);
  EXPECT_EQ(rgb16.data, (std::vector<uint8_t>{0x12, 0x12, 0x12, 0xfe, 0xfe, 0xfe}));

  Image same{1, 1, PixelFormat::kRgb8, {1, 2, 3}};
  EXPECT_EQ(toRgb8(same).data, same.data);
}

// Samples an RGB image through a Bayer filter whose top-left 2x2 block is `pattern`
// (indices of R=0 G=1 B=2, row-major), as a sensor would.
Image mosaic(const std::vector<uint8_t>& rgb, int w, int h, std::array<int, 4> pattern,
             PixelFormat f) {
  Image img{w, h, f, std::vector<uint8_t>(static_cast<size_t>(w) * h)};
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      img.data[y * w + x] = rgb[3 * (y * w + x) + pattern[(y % 2) * 2 + x % 2]];
  return img;
}

TEST(ToRgb8, BayerPatternsFollowGenICamNaming) {
  struct P {
    PixelFormat f;
    std::array<int, 4> pattern;
  };
  const P patterns[] = {{PixelFormat::kBayerRG8, {0, 1, 1, 2}},
                        {PixelFormat::kBayerGR8, {1, 0, 2, 1}},
                        {PixelFormat::kBayerGB8, {1, 2, 0, 1}},
                        {PixelFormat::kBayerBG8, {2, 1, 1, 0}}};
  for (const int w : {16, 15}) {
    const int h = w - 4;
    // Left half orange, right half teal, with a gentle vertical ramp: a wrong pattern swaps
    // red and blue, which the colour check sees at once.
    std::vector<uint8_t> rgb(static_cast<size_t>(w) * h * 3);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        uint8_t* p = &rgb[3 * (y * w + x)];
        const int ramp = 2 * y;
        if (x < w / 2) {
          p[0] = 220 - ramp, p[1] = 120, p[2] = 30 + ramp;
        } else {
          p[0] = 20 + ramp, p[1] = 140, p[2] = 200 - ramp;
        }
      }
    for (const auto& p : patterns) {
      SCOPED_TRACE(pixelFormatName(p.f));
      const Image out = toRgb8(mosaic(rgb, w, h, p.pattern, p.f));
      ASSERT_EQ(out.width, w);
      ASSERT_EQ(out.data.size(), rgb.size());
      int worst = 0;
      // Interior pixels away from the colour edge: bilinear demosaicing is exact on a ramp.
      for (int y = 2; y < h - 2; ++y)
        for (int x = 2; x < w - 2; ++x) {
          if (std::abs(x - w / 2) < 3) continue;
          for (int c = 0; c < 3; ++c)
            worst = std::max(worst, std::abs(out.data[3 * (y * w + x) + c] -
                                             rgb[3 * (y * w + x) + c]));
        }
      EXPECT_LE(worst, 2) << "width " << w;
    }
  }
}

TEST(ToRgb8, RejectsInconsistentImages) {
  auto expectError = [](const Image& img, const char* part) {
    try {
      toRgb8(img);
      ADD_FAILURE() << "no error; expected '" << part << "'";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    }
  };
  expectError(Image{4, 4, PixelFormat::kBayerRG8, std::vector<uint8_t>(15)}, "needs 16 bytes, has 15");
  expectError(Image{4, 4, PixelFormat::kMono16, std::vector<uint8_t>(16)}, "Mono16");
  expectError(Image{0, 4, PixelFormat::kMono8, {}}, "size must be positive");
  expectError(Image{1, 1, static_cast<PixelFormat>(42), {0}}, "unknown pixel format 42");
}

}  // namespace
}  // namespace mugen
