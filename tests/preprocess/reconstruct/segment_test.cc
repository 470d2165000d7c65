#include "preprocess/reconstruct/segment.h"

#include <gtest/gtest.h>

#include <algorithm>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "tests/support/images.h"
#include "tests/support/test_support.h"

namespace mugen::reconstruct {
namespace {

using test::solidImage;

void paint(Image* img, int x0, int y0, int x1, int y1, uint8_t r, uint8_t g, uint8_t b) {
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) {
      uint8_t* p = &img->data[(static_cast<size_t>(y) * img->width + x) * 3];
      p[0] = r, p[1] = g, p[2] = b;
    }
}

size_t countIn(const Mask& m, int x0, int y0, int x1, int y1) {
  size_t n = 0;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) n += m.at(x, y);
  return n;
}

// A plate of a warm grey floor; the performer wears a red shirt, dark trousers and a shirt whose
// colour is close to the floor's but of another hue; he casts a shadow.
struct Scene {
  Image plate = solidImage(200, 150, 150, 140, 120);
  Image image = plate;
  Scene() {
    paint(&image, 20, 20, 60, 80, 200, 40, 40);     // red: chroma differs
    paint(&image, 20, 80, 60, 140, 30, 30, 35);     // dark: far darker than any shadow
    paint(&image, 80, 20, 120, 80, 135, 145, 150);  // same brightness, bluish grey: hue differs
    paint(&image, 130, 40, 190, 140, 90, 84, 72);   // shadow: the plate's colour at 60%
    paint(&image, 140, 10, 146, 14, 250, 250, 250);  // speck: 24 px
  }
};

TEST(Segment, SeparatesPerformerFromShadowsAndPlate) {
  Scene s;
  SegmentParams p;
  SegmentStats st;
  const Mask m = segment(s.image, &s.plate, p, "test", &st);
  EXPECT_GT(countIn(m, 22, 22, 58, 78), 36u * 56u * 99 / 100) << "red shirt";
  EXPECT_GT(countIn(m, 22, 82, 58, 138), 36u * 56u * 99 / 100) << "dark trousers";
  EXPECT_GT(countIn(m, 82, 22, 118, 78), 36u * 56u * 99 / 100) << "near-background hue";
  EXPECT_EQ(countIn(m, 132, 42, 188, 138), 0u) << "shadow";
  EXPECT_EQ(countIn(m, 0, 0, 200, 18), 0u) << "speck is dropped";
  EXPECT_GE(st.components_dropped, 1);
  EXPECT_EQ(st.foreground_px, m.count());
}

TEST(Segment, PixelTestIsBrightnessInvariantButHueSensitive) {
  SegmentParams p;
  const float plate[3] = {0.6f, 0.55f, 0.45f};
  for (float k : {0.5f, 0.7f, 0.9f, 1.0f, 1.2f}) {
    const float shaded[3] = {plate[0] * k, plate[1] * k, plate[2] * k};
    EXPECT_FALSE(differsFromPlate(shaded, plate, p)) << "brightness x" << k;
  }
  const float darker[3] = {plate[0] * 0.3f, plate[1] * 0.3f, plate[2] * 0.3f};
  EXPECT_TRUE(differsFromPlate(darker, plate, p));
  const float hue[3] = {0.5f, 0.55f, 0.6f};  // same brightness, blue instead of yellow
  EXPECT_TRUE(differsFromPlate(hue, plate, p));
}

TEST(Segment, PerCameraThresholdsFromTheConfig) {
  const auto j = nlohmann::json::parse(R"({
    "on_error": "skip",
    "segmentation": {"chroma_threshold": 0.2, "morphology": [{"op": "open", "px": 0}],
                     "cameras": {"cam02": {"chroma_threshold": 0.05, "fill_holes_px": 30}}},
    "carve": {"voxel_size": 0.01, "capture_volume": {"min": [-1, -1, 0], "max": [1, 1, 2]}}
  })");
  const ReconstructConfig c = ReconstructConfig::fromJson(j, "config.json");
  EXPECT_EQ(c.on_error, ReconstructConfig::OnError::kSkip);
  EXPECT_DOUBLE_EQ(c.segmentFor("cam01").chroma_threshold, 0.2);
  EXPECT_DOUBLE_EQ(c.segmentFor("cam02").chroma_threshold, 0.05);
  EXPECT_EQ(c.segmentFor("cam02").fill_holes_px, 30);
  EXPECT_EQ(c.segmentFor("cam02").morphology.size(), 1u);  // inherited from the defaults
  EXPECT_DOUBLE_EQ(c.carve.voxel_size, 0.01);
  ASSERT_TRUE(c.carve.capture_volume.has_value());
  EXPECT_DOUBLE_EQ(c.carve.capture_volume->max().z(), 2.0);
  // Round trip through toJson.
  const ReconstructConfig d = ReconstructConfig::fromJson(c.toJson(), "again");
  EXPECT_DOUBLE_EQ(d.segmentFor("cam02").chroma_threshold, 0.05);

  // A hue 0.1 away from the plate's: foreground for the sensitive camera only.
  Image plate = solidImage(60, 60, 150, 140, 120);
  Image image = plate;
  paint(&image, 10, 10, 50, 50, 150, 140, 138);
  EXPECT_EQ(segment(image, &plate, c.segmentFor("cam01"), "cam01").count(), 0u);
  EXPECT_GT(segment(image, &plate, c.segmentFor("cam02"), "cam02").count(), 1400u);
}

TEST(Segment, ConfigErrorsNameTheField) {
  auto expectError = [](const char* text, const char* field) {
    try {
      ReconstructConfig::fromJson(nlohmann::json::parse(text), "cfg.json");
      ADD_FAILURE() << "no error for " << text;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  expectError(R"({"segmentation": {"chroma_treshold": 0.1}})", "segmentation.chroma_treshold");
  expectError(R"({"segmentation": {"chroma_threshold": "high"}})", "chroma_threshold");
  expectError(R"({"segmentation": {"method": "magic"}})", "method");
  expectError(R"({"segmentation": {"morphology": [{"op": "blur"}]}})", "morphology[0].op");
  expectError(R"({"segmentation": {"cameras": {"c1": {"cameras": {}}}}})", "cameras.c1.cameras");
  expectError(R"({"carve": {"voxel_size": -1}})", "carve.voxel_size");
  expectError(R"({"carve": {"capture_volume": {"min": [0, 0, 0], "max": [1, -1, 1]}}})",
              "capture_volume");
  expectError(R"({"surface": {"smoothing_lambda": 0.6, "smoothing_mu": -0.5}})", "smoothing_mu");
  expectError(R"({"on_error": "ignore"})", "on_error");
}

TEST(Segment, BadImagesAreErrorsNamingTheCamera) {
  Image plate = solidImage(40, 30, 100, 100, 100);
  Image small = solidImage(20, 30, 100, 100, 100);
  SegmentParams p;
  try {
    segment(small, &plate, p, "frame 3 camera cam07");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("frame 3 camera cam07"), std::string::npos);
  }
  Image truncated = plate;
  truncated.data.resize(100);
  EXPECT_THROW(segment(truncated, &plate, p, "x"), Error);
  EXPECT_THROW(segment(plate, nullptr, p, "x"), Error);  // background method needs a plate
}

TEST(Segment, ThresholdMethodAndMorphology) {
  Image img = solidImage(100, 100, 0, 0, 0);
  paint(&img, 30, 30, 70, 70, 200, 200, 200);
  paint(&img, 48, 48, 52, 52, 20, 20, 20);  // a dark hole in the object
  SegmentParams p;
  p.method = SegmentParams::Method::kThreshold;
  p.morphology = {{MorphologyStep::Op::kDilate, 3}, {MorphologyStep::Op::kErode, 3}};
  p.min_component_px = 0;
  const Mask m = segment(img, nullptr, p, "t");
  EXPECT_TRUE(m.at(50, 50)) << "closing fills the hole";
  EXPECT_FALSE(m.at(10, 10));
  EXPECT_NEAR(static_cast<double>(m.count()), 1600.0, 40.0);
}

// The whole-image segmentation gives, pixel by pixel, what the per-pixel test says: also for
// differences right at the noise floor, where a shortcut in integers could disagree with it.
TEST(Segment, ImageMaskIsThePixelTestEverywhere) {
  const int w = 256, h = 200;
  Image plate = solidImage(w, h, 0, 0, 0), img = plate;
  uint32_t state = 12345;
  auto next = [&] { return state = state * 1664525u + 1013904223u, state >> 24; };
  for (size_t i = 0; i < plate.data.size(); i += 3) {
    for (int k = 0; k < 3; ++k) plate.data[i + k] = static_cast<uint8_t>(next());
    // Mostly small differences (squared sums around the 0.04 floor: about 104 in bytes), some
    // of any size.
    const bool small = next() < 220;
    for (int k = 0; k < 3; ++k) {
      const int d = small ? static_cast<int>(next() % 15) - 7 : static_cast<int>(next()) - 128;
      img.data[i + k] = static_cast<uint8_t>(std::clamp(plate.data[i + k] + d, 0, 255));
    }
  }
  for (double noise : {0.04, 0.0, 0.1}) {
    SegmentParams p;
    p.blur_px = 0;
    p.morphology.clear();
    p.min_component_px = 0;
    p.noise_floor = noise;
    const Mask m = segment(img, &plate, p, "t");
    size_t fg = 0;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const uint8_t* a = &img.data[(static_cast<size_t>(y) * w + x) * 3];
        const uint8_t* b = &plate.data[(static_cast<size_t>(y) * w + x) * 3];
        const float s = 1.0f / 255.0f;  // as the segmentation scales bytes
        const float I[3] = {a[0] * s, a[1] * s, a[2] * s};
        const float B[3] = {b[0] * s, b[1] * s, b[2] * s};
        ASSERT_EQ(m.at(x, y), differsFromPlate(I, B, p)) << "pixel " << x << "," << y << " noise " << noise;
        fg += m.at(x, y);
      }
    EXPECT_GT(fg, 1000u);
    EXPECT_LT(fg, static_cast<size_t>(w) * h);
  }
}

TEST(Segment, MaskPngRoundTrip) {
  test::TempDir dir;
  Mask m(31, 17);
  for (int i = 0; i < 31 * 17; i += 3) m.data[i] = 255;
  writeMaskPng(dir.str("m.png"), m);
  const Mask back = readMaskPng(dir.str("m.png"));
  EXPECT_EQ(back.data, m.data);
  EXPECT_DOUBLE_EQ(maskIoU(m, back), 1.0);
  EXPECT_THROW(readMaskPng(dir.str("absent.png")), Error);
}

}  // namespace
}  // namespace mugen::reconstruct
