#include "core/take_codec.h"

#include <lz4.h>
#include <lz4hc.h>
#include <zstd.h>

#include <cstring>
#include <memory>

#include "core/error.h"
#include "core/fileio.h"

namespace mugen {

namespace {

// Distance in samples to the same-colour neighbour along a row, and in rows above.
int leftStep(PixelFormat f) {
  switch (f) {
    case PixelFormat::kRgb8: return 3;
    case PixelFormat::kBayerRG8:
    case PixelFormat::kBayerGR8:
    case PixelFormat::kBayerGB8:
    case PixelFormat::kBayerBG8: return 2;
    default: return 1;
  }
}
int upStep(PixelFormat f) { return leftStep(f) == 2 ? 2 : 1; }

template <typename S>
S load(const uint8_t* p) {
  S v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
template <typename S>
void store(uint8_t* p, S v) {
  std::memcpy(p, &v, sizeof v);
}

// S is the sample type (uint8_t, or uint16_t for Mono16); row_samples per row.
template <typename S>
void filterRows(FrameFilter f, const uint8_t* in, uint8_t* out, size_t rows, size_t row_samples,
                size_t left, size_t up) {
  constexpr size_t b = sizeof(S);
  const size_t row_bytes = row_samples * b;
  for (size_t r = 0; r < rows; ++r) {
    const uint8_t* src = in + r * row_bytes;
    uint8_t* dst = out + r * row_bytes;
    if (f == FrameFilter::kLeft) {
      const size_t head = std::min(left, row_samples);
      std::memcpy(dst, src, head * b);
      for (size_t x = head; x < row_samples; ++x)
        store<S>(dst + x * b, static_cast<S>(load<S>(src + x * b) - load<S>(src + (x - left) * b)));
    } else if (r < up) {
      std::memcpy(dst, src, row_bytes);
    } else {
      const uint8_t* above = src - up * row_bytes;
      for (size_t x = 0; x < row_samples; ++x)
        store<S>(dst + x * b, static_cast<S>(load<S>(src + x * b) - load<S>(above + x * b)));
    }
  }
}

template <typename S>
void unfilterRows(FrameFilter f, uint8_t* d, size_t rows, size_t row_samples, size_t left, size_t up) {
  constexpr size_t b = sizeof(S);
  const size_t row_bytes = row_samples * b;
  for (size_t r = 0; r < rows; ++r) {
    uint8_t* row = d + r * row_bytes;
    if (f == FrameFilter::kLeft) {
      for (size_t x = left; x < row_samples; ++x)
        store<S>(row + x * b, static_cast<S>(load<S>(row + x * b) + load<S>(row + (x - left) * b)));
    } else if (r >= up) {
      const uint8_t* above = row - up * row_bytes;
      for (size_t x = 0; x < row_samples; ++x)
        store<S>(row + x * b, static_cast<S>(load<S>(row + x * b) + load<S>(above + x * b)));
    }
  }
}

struct ZstdContexts {
  ZSTD_CCtx* c = ZSTD_createCCtx();
  ZSTD_DCtx* d = ZSTD_createDCtx();
  ~ZstdContexts() {
    ZSTD_freeCCtx(c);
    ZSTD_freeDCtx(d);
  }
};
ZstdContexts& zstdContexts() {
  thread_local ZstdContexts ctx;
  return ctx;
}

std::vector<uint8_t>& scratch() {
  thread_local std::vector<uint8_t> buf;
  return buf;
}

bool knownFilter(FrameFilter f) { return f == FrameFilter::kNone || f == FrameFilter::kLeft || f == FrameFilter::kUp; }

}  // namespace

std::string frameEncodingName(const FrameEncoding& e) {
  std::string s = e.codec == FrameCodec::kZstd ? "zstd" : e.codec == FrameCodec::kLz4 ? "lz4" : "raw";
  if (e.filter == FrameFilter::kLeft) s += "+left";
  if (e.filter == FrameFilter::kUp) s += "+up";
  return s;
}

bool parseFrameEncoding(const std::string& name, FrameEncoding* out) {
  FrameEncoding e;
  std::string s = name;
  const size_t colon = s.find(':');
  if (colon != std::string::npos) {
    const std::string lv = s.substr(colon + 1);
    if (lv.empty() || lv.size() > 2 || lv.find_first_not_of("0123456789") != std::string::npos) return false;
    e.level = std::stoi(lv);
    s = s.substr(0, colon);
  }
  const size_t plus = s.find('+');
  const std::string codec = s.substr(0, plus);
  const std::string filter = plus == std::string::npos ? "" : s.substr(plus + 1);
  if (codec == "raw") e.codec = FrameCodec::kRaw;
  else if (codec == "zstd") e.codec = FrameCodec::kZstd;
  else if (codec == "lz4") e.codec = FrameCodec::kLz4;
  else return false;
  if (filter.empty() && plus == std::string::npos) e.filter = FrameFilter::kNone;
  else if (filter == "left") e.filter = FrameFilter::kLeft;
  else if (filter == "up") e.filter = FrameFilter::kUp;
  else return false;
  if (e.codec == FrameCodec::kRaw && (e.filter != FrameFilter::kNone || colon != std::string::npos)) return false;
  if (e.codec == FrameCodec::kZstd && (e.level < 1 || e.level > 19)) return false;
  if (e.codec == FrameCodec::kLz4 && (e.level < 1 || e.level > 12)) return false;
  *out = e;
  return true;
}

FrameEncoding defaultFrameEncoding() { return {FrameCodec::kZstd, FrameFilter::kLeft, 1}; }

void applyFrameFilter(FrameFilter f, const Image& img, uint8_t* out) {
  const size_t rows = static_cast<size_t>(img.height), w = static_cast<size_t>(img.width);
  if (f == FrameFilter::kNone) {
    std::memcpy(out, img.data.data(), img.data.size());
    return;
  }
  const size_t left = static_cast<size_t>(leftStep(img.format)), up = static_cast<size_t>(upStep(img.format));
  if (img.format == PixelFormat::kMono16)
    filterRows<uint16_t>(f, img.data.data(), out, rows, w, left, up);
  else
    filterRows<uint8_t>(f, img.data.data(), out, rows, w * bytesPerPixel(img.format), left, up);
}

void undoFrameFilter(FrameFilter f, int width, int height, PixelFormat format, uint8_t* data) {
  if (f == FrameFilter::kNone) return;
  const size_t rows = static_cast<size_t>(height), w = static_cast<size_t>(width);
  const size_t left = static_cast<size_t>(leftStep(format)), up = static_cast<size_t>(upStep(format));
  if (format == PixelFormat::kMono16)
    unfilterRows<uint16_t>(f, data, rows, w, left, up);
  else
    unfilterRows<uint8_t>(f, data, rows, w * bytesPerPixel(format), left, up);
}

EncodedFrame encodeFrame(const Image& img, const FrameEncoding& enc) {
  EncodedFrame out;
  if (enc.codec == FrameCodec::kRaw) return out;
  const size_t n = img.data.size();
  MUGEN_CHECK(n == img.expectedSize() && n > 0, "frame encoder",
              "image has " << n << " bytes for " << img.width << "x" << img.height << " "
                           << pixelFormatName(img.format));
  MUGEN_CHECK(knownFilter(enc.filter), "frame encoder", "unknown filter " << static_cast<int>(enc.filter));
  const uint8_t* src = img.data.data();
  if (enc.filter != FrameFilter::kNone) {
    auto& tmp = scratch();
    tmp.resize(n);
    applyFrameFilter(enc.filter, img, tmp.data());
    src = tmp.data();
  }
  const size_t bound = enc.codec == FrameCodec::kZstd ? ZSTD_compressBound(n)
                                                      : static_cast<size_t>(LZ4_compressBound(static_cast<int>(n)));
  out.bytes.resize(kCompressedPrefixBytes + bound);
  const uint32_t crc = crc32(img.data.data(), n);
  std::memcpy(out.bytes.data(), &crc, 4);
  uint8_t* dst = out.bytes.data() + kCompressedPrefixBytes;
  size_t written = 0;
  if (enc.codec == FrameCodec::kZstd) {
    written = ZSTD_compressCCtx(zstdContexts().c, dst, bound, src, n, enc.level);
    MUGEN_CHECK(!ZSTD_isError(written), "frame encoder", "zstd: " << ZSTD_getErrorName(written));
  } else {
    MUGEN_CHECK(n <= static_cast<size_t>(LZ4_MAX_INPUT_SIZE), "frame encoder", "image too large for lz4");
    const int r = enc.level > 1 ? LZ4_compress_HC(reinterpret_cast<const char*>(src), reinterpret_cast<char*>(dst),
                                                  static_cast<int>(n), static_cast<int>(bound), enc.level)
                                : LZ4_compress_default(reinterpret_cast<const char*>(src), reinterpret_cast<char*>(dst),
                                                       static_cast<int>(n), static_cast<int>(bound));
    MUGEN_CHECK(r > 0, "frame encoder", "lz4 compression failed");
    written = static_cast<size_t>(r);
  }
  if (kCompressedPrefixBytes + written >= n) return EncodedFrame{};  // incompressible: raw
  out.bytes.resize(kCompressedPrefixBytes + written);
  out.bytes.shrink_to_fit();
  out.encoding = enc;
  return out;
}

void decodeFramePayload(FrameCodec codec, FrameFilter filter, const uint8_t* data, size_t n, Image* img,
                        const std::string& where) {
  const size_t raw = img->expectedSize();
  MUGEN_CHECK(knownFilter(filter), where, "unknown prediction filter id " << static_cast<int>(filter));
  if (codec == FrameCodec::kRaw) {
    MUGEN_CHECK(filter == FrameFilter::kNone, where, "a raw record has filter id " << static_cast<int>(filter));
    MUGEN_CHECK(n == raw, where, "raw payload of " << n << " bytes for an image of " << raw);
    img->data.assign(data, data + n);
    return;
  }
  MUGEN_CHECK(codec == FrameCodec::kZstd || codec == FrameCodec::kLz4, where,
              "unknown codec id " << static_cast<int>(codec));
  MUGEN_CHECK(n > kCompressedPrefixBytes, where,
              "compressed payload of " << n << " bytes is shorter than its " << kCompressedPrefixBytes
                                       << "-byte prefix");
  const uint32_t want_crc = load<uint32_t>(data);
  const uint8_t* src = data + kCompressedPrefixBytes;
  const size_t sn = n - kCompressedPrefixBytes;
  if (codec == FrameCodec::kZstd) {
    const unsigned long long size = ZSTD_getFrameContentSize(src, sn);
    MUGEN_CHECK(size != ZSTD_CONTENTSIZE_ERROR, where, "not a zstd frame");
    MUGEN_CHECK(size == raw, where,
                "zstd frame holds " << (size == ZSTD_CONTENTSIZE_UNKNOWN ? std::string("an unknown number of")
                                                                         : std::to_string(size))
                                    << " bytes, the image " << raw);
    img->data.resize(raw);
    const size_t got = ZSTD_decompressDCtx(zstdContexts().d, img->data.data(), raw, src, sn);
    MUGEN_CHECK(!ZSTD_isError(got), where, "zstd: " << ZSTD_getErrorName(got));
    MUGEN_CHECK(got == raw, where, "zstd decoded " << got << " bytes, the image has " << raw);
  } else {
    MUGEN_CHECK(sn <= static_cast<size_t>(LZ4_MAX_INPUT_SIZE) && raw <= static_cast<size_t>(LZ4_MAX_INPUT_SIZE),
                where, "lz4 block too large");
    // An LZ4 block expands at most 255-fold: a longer image cannot be in it.
    MUGEN_CHECK(raw <= 255 * sn + 16, where, "lz4 block of " << sn << " bytes cannot hold an image of " << raw);
    img->data.resize(raw);
    const int got = LZ4_decompress_safe(reinterpret_cast<const char*>(src), reinterpret_cast<char*>(img->data.data()),
                                        static_cast<int>(sn), static_cast<int>(raw));
    MUGEN_CHECK(got >= 0, where, "lz4: the block is malformed");
    MUGEN_CHECK(static_cast<size_t>(got) == raw, where, "lz4 decoded " << got << " bytes, the image has " << raw);
  }
  undoFrameFilter(filter, img->width, img->height, img->format, img->data.data());
  MUGEN_CHECK(crc32(img->data.data(), raw) == want_crc, where,
              "decoded image checksum mismatch: the compressed frame is corrupted");
}

}  // namespace mugen
