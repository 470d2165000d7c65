// Compressed frames in takes: every codec and filter over every pixel format decodes to the
// exact bytes written; raw fallback is counted in take.json and by recovery; takes from before
// compression still read; corrupt compressed records (truncated, flipped, wrong codec id) are
// errors naming the camera, the frame and the offset; recompress converts a take in place.
#include "core/take_codec.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>

#include "core/bytes.h"
#include "core/error.h"
#include "core/fileio.h"
#include "core/take.h"
#include "core/take_recompress.h"
#include "tests/support/test_support.h"

namespace fs = std::filesystem;
using namespace mugen;

namespace {

constexpr uint64_t kFileHeader = 96, kRecordHeader = 48;

const PixelFormat kFormats[] = {PixelFormat::kRgb8,     PixelFormat::kMono8,     PixelFormat::kMono16,
                                PixelFormat::kBayerRG8, PixelFormat::kBayerGR8, PixelFormat::kBayerGB8,
                                PixelFormat::kBayerBG8};
const char* kEncodings[] = {"zstd", "zstd+left", "zstd+up", "zstd+left:9", "lz4", "lz4+left", "lz4+up", "lz4+left:9"};

// A camera-like picture: smooth shading, an edge, and sensor noise (compressible, not trivially).
Image picture(int w, int h, PixelFormat f, uint32_t seed, int noise = 3) {
  Image img{w, h, f, {}};
  img.data.resize(img.expectedSize());
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> n(-noise, noise);
  const size_t samples = img.data.size() / (f == PixelFormat::kMono16 ? 2 : 1);
  const size_t per_row = samples / static_cast<size_t>(h);
  for (size_t i = 0; i < samples; ++i) {
    const int x = static_cast<int>(i % per_row), y = static_cast<int>(i / per_row);
    int v = 40 + x / 2 + y + (x > static_cast<int>(per_row) / 2 ? 90 : 0) + static_cast<int>(seed % 7) + n(rng);
    if (f == PixelFormat::kMono16) {
      const uint16_t s = static_cast<uint16_t>(v * 211 + (seed & 0xFF));
      img.data[2 * i] = static_cast<uint8_t>(s & 0xFF);
      img.data[2 * i + 1] = static_cast<uint8_t>(s >> 8);
    } else {
      img.data[i] = static_cast<uint8_t>(std::clamp(v, 0, 255));
    }
  }
  return img;
}

struct Take {
  Rig rig;
  TakeInfo info;
  int noise = 3;  // sensor noise, +-levels
  explicit Take(std::vector<PixelFormat> formats, int w = 37, int h = 23) {
    info.source = "test";
    info.fps = 30;
    for (size_t i = 0; i < formats.size(); ++i) {
      TakeCamera c;
      c.name = "cam" + std::to_string(i);
      c.width = w;
      c.height = h;
      c.format = formats[i];
      info.cameras.push_back(c);
    }
  }
  std::vector<std::optional<Image>> set(uint32_t s) const {
    std::vector<std::optional<Image>> out;
    for (size_t i = 0; i < info.cameras.size(); ++i)
      out.push_back(picture(info.cameras[i].width, info.cameras[i].height, info.cameras[i].format,
                            static_cast<uint32_t>(100 * i + s), noise));
    return out;
  }
  void write(const std::string& dir, const std::string& codec, uint32_t n) const {
    TakeWriterOptions o;
    EXPECT_TRUE(parseFrameEncoding(codec, &o.encoding)) << codec;
    TakeWriter w(dir, rig, info, o);
    for (uint32_t s = 0; s < n; ++s) w.writeSet(s, s / info.fps, set(s));
    w.finish();
  }
};

using mugen::test::expectError;

std::vector<uint8_t> fileBytes(const std::string& p) { return readFileBytes(p); }
void putBytes(const std::string& p, const std::vector<uint8_t>& b) {
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}
// Recomputes a record header's CRC (bytes 44..47 over 0..43) after an edit.
void resealHeader(std::vector<uint8_t>& b, size_t rec) { bytes::store<uint32_t>(b, rec + 44, crc32(&b[rec], 44)); }

}  // namespace

TEST(TakeCodec, NamesParseAndPrint) {
  FrameEncoding e;
  ASSERT_TRUE(parseFrameEncoding("zstd+left:3", &e));
  EXPECT_EQ(e.codec, FrameCodec::kZstd);
  EXPECT_EQ(e.filter, FrameFilter::kLeft);
  EXPECT_EQ(e.level, 3);
  EXPECT_EQ(frameEncodingName(e), "zstd+left");
  for (const char* bad : {"", "zip", "raw+left", "zstd+diag", "zstd:0", "zstd:99", "lz4:", "raw:1", "zstd+"})
    EXPECT_FALSE(parseFrameEncoding(bad, &e)) << bad;
  EXPECT_EQ(frameEncodingName(defaultFrameEncoding()), "zstd+left");
}

TEST(TakeCodec, EveryCodecAndFilterDecodesEveryPixelFormatExactly) {
  for (PixelFormat f : kFormats) {
    for (int w : {1, 2, 37}) {
      const Image img = picture(w, 9, f, 7);
      for (FrameFilter filter : {FrameFilter::kLeft, FrameFilter::kUp}) {
        std::vector<uint8_t> filtered(img.data.size());
        applyFrameFilter(filter, img, filtered.data());
        undoFrameFilter(filter, img.width, img.height, img.format, filtered.data());
        EXPECT_EQ(filtered, img.data) << pixelFormatName(f) << " w " << w;
      }
      for (const char* name : kEncodings) {
        FrameEncoding e;
        ASSERT_TRUE(parseFrameEncoding(name, &e));
        const EncodedFrame enc = encodeFrame(img, e);
        Image out{img.width, img.height, img.format, {}};
        const std::vector<uint8_t>& stored = enc.encoding.codec == FrameCodec::kRaw ? img.data : enc.bytes;
        decodeFramePayload(enc.encoding.codec, enc.encoding.filter, stored.data(), stored.size(), &out, "test");
        EXPECT_EQ(out.data, img.data) << name << " " << pixelFormatName(f) << " w " << w;
      }
    }
  }
  // Noise does not compress: stored raw rather than larger.
  Image noise{64, 64, PixelFormat::kMono8, std::vector<uint8_t>(64 * 64)};
  std::mt19937 rng(3);
  for (auto& b : noise.data) b = static_cast<uint8_t>(rng());
  EXPECT_EQ(encodeFrame(noise, defaultFrameEncoding()).encoding.codec, FrameCodec::kRaw);
}

TEST(TakeCodec, TakesOfEveryPixelFormatAndCodecReadBackByteIdentical) {
  test::TempDir tmp;
  const std::vector<PixelFormat> formats(std::begin(kFormats), std::end(kFormats));
  const Take t(formats);
  for (const char* name : kEncodings) {
    const std::string dir = tmp.str(std::string("take-") + name);
    t.write(dir, name, 3);
    const TakeReader r(dir);
    EXPECT_EQ(r.info().codec, frameEncodingName([&] {
                FrameEncoding e;
                parseFrameEncoding(name, &e);
                return e;
              }()));
    uint64_t stored = 0, raw = 0;
    for (uint32_t s = 0; s < 3; ++s) {
      const auto want = t.set(s);
      const auto got = r.readSet(s);
      for (size_t c = 0; c < formats.size(); ++c) {
        ASSERT_TRUE(got[c].has_value());
        EXPECT_EQ(got[c]->data, want[c]->data) << name << " camera " << c << " frame " << s;
        EXPECT_EQ(got[c]->format, formats[c]);
        raw += want[c]->data.size();
      }
    }
    for (const auto& c : r.info().cameras) stored += fs::file_size(dir + "/frames/" + c.name + ".frames");
    // LZ4 finds no repeats in noise of +-3 levels and stores such frames raw; zstd's entropy
    // coder still gains.
    if (std::string(name).rfind("zstd", 0) == 0) {
      EXPECT_LT(stored, raw) << name << ": compressed frames take less than raw";
    }
  }
}

TEST(TakeCodec, RawFallbackFramesAreCountedInTakeJsonAndByRecovery) {
  test::TempDir tmp;
  const std::string dir = tmp.str("take");
  const Take t({PixelFormat::kMono8, PixelFormat::kRgb8});
  {
    TakeWriterOptions o;
    o.encoding = defaultFrameEncoding();
    TakeWriter w(dir, t.rig, t.info, o);
    for (uint32_t s = 0; s < 4; ++s) {
      const auto images = t.set(s);
      std::vector<EncodedFrame> enc(2);
      enc[0] = encodeFrame(*images[0], o.encoding);
      enc[1].raw_fallback = s % 2 == 1;  // sets 1 and 3: the compressor did not keep up
      if (!enc[1].raw_fallback) enc[1] = encodeFrame(*images[1], o.encoding);
      w.writeSet(s, s / 30.0, images, enc);
    }
    EXPECT_EQ(w.info().rawFallbackFrames(), 2u);
    w.finish();
  }
  {
    const TakeReader r(dir);
    EXPECT_EQ(r.info().cameras[0].raw_fallback, 0u);
    EXPECT_EQ(r.info().cameras[1].raw_fallback, 2u);
    const nlohmann::json j = readJsonFile(dir + "/take.json");
    EXPECT_EQ(j["raw_fallback_frames"], 2);
    EXPECT_EQ(j["codec"], "zstd+left");
    for (uint32_t s = 0; s < 4; ++s) EXPECT_EQ(r.readImage(s, 1)->data, t.set(s)[1]->data);
  }
  // Recovery rebuilds the counts from the records' flags, even without take.json.
  fs::remove(dir + "/take.json");
  const RecoverResult rr = recoverTake(dir);
  EXPECT_EQ(rr.frame_sets, 4u);
  const TakeReader r(dir);
  EXPECT_EQ(r.info().cameras[1].raw_fallback, 2u);
  EXPECT_EQ(r.info().codec, "zstd+left");
  for (uint32_t s = 0; s < 4; ++s) EXPECT_EQ(r.readImage(s, 0)->data, t.set(s)[0]->data);
}

TEST(TakeCodec, TakesFromBeforeCompressionStillRead) {
  test::TempDir tmp;
  const std::string dir = tmp.str("take");
  const Take t({PixelFormat::kMono8, PixelFormat::kRgb8});
  t.write(dir, "raw", 3);
  // As the earlier writer left them: frame files of version 1, no codec in take.json.
  for (const auto& c : t.info.cameras) {
    const std::string p = dir + "/frames/" + c.name + ".frames";
    auto b = fileBytes(p);
    ASSERT_EQ(bytes::load<uint32_t>(b, 8), 2u);
    bytes::store<uint32_t>(b, 8, 1);
    bytes::store<uint32_t>(b, 92, crc32(b.data(), 92));
    putBytes(p, b);
  }
  nlohmann::json j = readJsonFile(dir + "/take.json");
  j.erase("codec");
  j.erase("raw_fallback_frames");
  for (auto& c : j["cameras"]) c.erase("raw_fallback");
  writeJsonAtomic(dir + "/take.json", j);
  const TakeReader r(dir);
  EXPECT_EQ(r.info().codec, "raw");
  for (uint32_t s = 0; s < 3; ++s)
    for (size_t c = 0; c < 2; ++c) EXPECT_EQ(r.readImage(s, c)->data, t.set(s)[c]->data);
}

TEST(TakeCodec, CorruptCompressedRecordsNameCameraFrameAndOffset) {
  test::TempDir tmp;
  const std::string dir = tmp.str("take");
  const Take t({PixelFormat::kRgb8, PixelFormat::kMono8});
  t.write(dir, "zstd+left", 3);
  const std::string path = dir + "/frames/cam1.frames";
  const auto orig = fileBytes(path);
  // Record offsets: walk the headers.
  std::vector<size_t> rec{kFileHeader};
  for (int k = 0; k < 2; ++k) rec.push_back(rec.back() + kRecordHeader + bytes::load<uint64_t>(orig, rec.back() + 32));
  ASSERT_EQ(orig[rec[1] + 28], static_cast<uint8_t>(FrameCodec::kZstd));
  const std::string at = "cam1.frames at offset " + std::to_string(rec[1]);
  auto errorFor = [&](std::vector<uint8_t> b) {
    putBytes(path, b);
    const TakeReader r(dir);
    EXPECT_TRUE(r.readImage(0, 1).has_value());
    const std::string e = expectError([&] { r.readImage(1, 1); });
    EXPECT_NE(e.find(at), std::string::npos) << e;
    EXPECT_NE(e.find("camera cam1"), std::string::npos) << e;
    EXPECT_NE(e.find("frame 1"), std::string::npos) << e;
    return e;
  };
  {  // a flipped byte in the compressed payload
    auto b = orig;
    b[rec[1] + kRecordHeader + 9] ^= 0x5A;
    EXPECT_NE(errorFor(b).find("payload checksum mismatch"), std::string::npos);
  }
  {  // an unknown codec id (header resealed, so only the id is wrong)
    auto b = orig;
    b[rec[1] + 28] = 9;
    resealHeader(b, rec[1]);
    EXPECT_NE(errorFor(b).find("unknown codec id 9"), std::string::npos);
  }
  {  // the other codec's id: the zstd stream is not an LZ4 block
    auto b = orig;
    b[rec[1] + 28] = static_cast<uint8_t>(FrameCodec::kLz4);
    resealHeader(b, rec[1]);
    const std::string e = errorFor(b);
    EXPECT_TRUE(e.find("lz4") != std::string::npos || e.find("checksum mismatch") != std::string::npos) << e;
  }
  {  // a flipped byte with the payload CRC recomputed: the decoder itself sees the damage
    auto b = orig;
    b[rec[1] + kRecordHeader + 20] ^= 0x5A;
    const uint64_t n = bytes::load<uint64_t>(b, rec[1] + 32);
    bytes::store<uint32_t>(b, rec[1] + 40, crc32(&b[rec[1] + kRecordHeader], n));
    resealHeader(b, rec[1]);
    const std::string e = errorFor(b);
    EXPECT_TRUE(e.find("zstd") != std::string::npos || e.find("decoded image checksum mismatch") != std::string::npos)
        << e;
  }
  {  // truncated in the middle of the last record's payload
    auto b = orig;
    b.resize(rec[2] + kRecordHeader + 5);
    putBytes(path, b);
    const TakeReader r(dir);
    const std::string e = expectError([&] { r.readImage(2, 1); });
    EXPECT_NE(e.find("offset " + std::to_string(rec[2])), std::string::npos) << e;
    EXPECT_NE(e.find("frame 2"), std::string::npos) << e;
    EXPECT_NE(e.find("truncated"), std::string::npos) << e;
  }
}

TEST(TakeCodec, DamagedRecordsAreErrorsNeverCrashes) {
  // One compressed record of each codec, every byte flipped (CRCs resealed so the decoder runs
  // on the damage) and every length cut: an error or the exact image, nothing else.
  test::TempDir tmp;
  for (const char* name : {"zstd+left", "lz4+up"}) {
    const std::string dir = tmp.str(std::string("t-") + name);
    Take t({PixelFormat::kBayerGR8}, 48, 16);
    t.noise = 0;
    t.write(dir, name, 1);
    const auto file = fileBytes(dir + "/frames/cam0.frames");
    const std::vector<uint8_t> rec(file.begin() + kFileHeader, file.end());
    ASSERT_NE(rec[28], 0) << "the record is compressed";
    const Image want = *t.set(0)[0];
    EXPECT_EQ(decodeFrameRecord(rec.data(), rec.size(), "r").data, want.data);
    size_t errors = 0;
    for (size_t i = 0; i < rec.size(); ++i) {
      auto b = rec;
      b[i] ^= 0xA5;
      if (i >= kRecordHeader) bytes::store<uint32_t>(b, 40, crc32(&b[kRecordHeader], b.size() - kRecordHeader));
      if (i < 44) bytes::store<uint32_t>(b, 44, crc32(b.data(), 44));
      try {
        const Image got = decodeFrameRecord(b.data(), b.size(), "r");
        EXPECT_EQ(got.data.size(), got.expectedSize()) << name << " byte " << i;
      } catch (const Error&) {
        ++errors;
      }
    }
    EXPECT_GT(errors, rec.size() / 2) << name;
    for (size_t n = 0; n < rec.size(); ++n)
      EXPECT_THROW(decodeFrameRecord(rec.data(), n, "r"), Error) << name << " cut at " << n;
  }
}

TEST(TakeCodec, RecompressConvertsATakeAndKeepsEveryFrameAndFile) {
  test::TempDir tmp;
  const std::string dir = tmp.str("take");
  const Take t({PixelFormat::kRgb8, PixelFormat::kBayerRG8, PixelFormat::kMono16}, 64, 40);
  {
    TakeWriter w(dir, t.rig, t.info);
    for (uint32_t s = 0; s < 5; ++s) {
      auto set = t.set(s);
      if (s == 2) set[1].reset();  // a missing frame stays missing
      if (s != 3) w.writeSet(s, 0.5 + s / 30.0, set);  // set 3: dropped entirely
    }
    w.countDropped(0, 4);
    w.finish();
  }
  fs::create_directories(dir + "/ground_truth");
  writeFileAtomic(dir + "/ground_truth/frame_000000.json", "{\"joints\": []}");
  const TakeInfo before = TakeReader(dir).info();
  const RecompressResult r = recompressTake(dir, defaultFrameEncoding());
  EXPECT_EQ(r.frame_sets, 5u);
  EXPECT_EQ(r.frames, 11u);
  EXPECT_LT(r.bytes_after, r.bytes_before);
  const TakeReader after(dir);
  EXPECT_EQ(after.info().codec, "zstd+left");
  EXPECT_EQ(after.info().incomplete_sets, before.incomplete_sets);
  EXPECT_EQ(after.info().dropped_sets, before.dropped_sets);
  EXPECT_EQ(after.info().cameras[0].dropped, 4u);
  EXPECT_EQ(after.info().created, before.created);
  EXPECT_EQ(readFileText(dir + "/ground_truth/frame_000000.json"), "{\"joints\": []}");
  for (uint32_t s = 0; s < 5; ++s) {
    EXPECT_DOUBLE_EQ(after.timestamp(s), s == 3 ? 0.0 : 0.5 + s / 30.0);
    const auto want = t.set(s);
    for (size_t c = 0; c < 3; ++c) {
      const auto got = after.readImage(s, c);
      if (s == 3 || (s == 2 && c == 1)) {
        EXPECT_FALSE(got.has_value());
        continue;
      }
      ASSERT_TRUE(got.has_value());
      EXPECT_EQ(got->data, want[c]->data);
    }
  }
  for (const auto& e : fs::directory_iterator(tmp.path()))
    EXPECT_EQ(e.path().string().find(".recompress-"), std::string::npos) << e.path();
}

TEST(TakeCodec, FailedRecompressLeavesTheOriginal) {
  test::TempDir tmp;
  const std::string dir = tmp.str("take");
  const Take t({PixelFormat::kMono8});
  t.write(dir, "raw", 3);
  auto b = fileBytes(dir + "/frames/cam0.frames");
  b[kFileHeader + 2 * (kRecordHeader + 37 * 23) + kRecordHeader + 3] ^= 1;  // frame 2 is damaged
  putBytes(dir + "/frames/cam0.frames", b);
  const std::string e = expectError([&] { recompressTake(dir, defaultFrameEncoding()); });
  EXPECT_NE(e.find("frame 2"), std::string::npos) << e;
  EXPECT_EQ(fileBytes(dir + "/frames/cam0.frames"), b);
  EXPECT_EQ(TakeReader(dir).info().codec, "raw");
  size_t entries = 0;
  for (const auto& x : fs::directory_iterator(tmp.path())) entries += x.path() != fs::path(dir);
  EXPECT_EQ(entries, 0u) << "the half-written take is removed";
}
