// Lossless frame codecs compared on real and virtual-studio pictures: the candidates for take
// payloads (zstd and LZ4 with and without the per-row prediction filters of core/take_codec.h)
// and the peers FFV1 (libavcodec) and PNG (libpng). For each picture set and pixel format it
// prints the stored size as a share of raw and the single-thread encode and decode speed in MB
// of raw image per second, after checking that every picture decodes to its exact bytes.
//
// Pictures: the Panoptic basketball images (JPEG, 640x360) and the Middlebury dino ring (PNG,
// 640x480) from ../shared/data, and every frame of the takes listed in MUGEN_CODEC_BENCH_TAKES
// (colon-separated; e.g. a `mugen-capture record --backend sim` take). Each RGB8 picture also
// gives a Mono8 one (its luma) and a BayerRG8 one (its RGGB mosaic), as a mono or Bayer sensor
// would have seen it. MUGEN_CODEC_BENCH_IMAGES caps the pictures per set (default 16).
// Speeds are MB of raw image per second of this thread's processor time (one core).
#include <png.h>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavutil/frame.h>
#include <libavutil/opt.h>
}

#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <iostream>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/take.h"
#include "core/take_codec.h"

namespace fs = std::filesystem;
using namespace mugen;

namespace {

using Bytes = std::vector<uint8_t>;

// Processor time of this thread: speeds per core that the other processes on a shared host do
// not dilute (each codec runs on the calling thread).
double now() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// ---- pictures ---------------------------------------------------------------------------------

Image fromMat(const cv::Mat& bgr) {
  Image img;
  img.width = bgr.cols;
  img.height = bgr.rows;
  img.format = PixelFormat::kRgb8;
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  img.data.assign(rgb.data, rgb.data + rgb.total() * 3);
  return img;
}

Image toMono(const Image& rgb) {
  Image m{rgb.width, rgb.height, PixelFormat::kMono8, {}};
  m.data.resize(static_cast<size_t>(rgb.width) * rgb.height);
  for (size_t p = 0; p < m.data.size(); ++p) {
    const uint8_t* s = &rgb.data[3 * p];
    m.data[p] = static_cast<uint8_t>((77 * s[0] + 150 * s[1] + 29 * s[2] + 128) >> 8);
  }
  return m;
}

Image toBayer(const Image& rgb) {  // RGGB: R at (even, even), B at (odd, odd)
  Image b{rgb.width, rgb.height, PixelFormat::kBayerRG8, {}};
  b.data.resize(static_cast<size_t>(rgb.width) * rgb.height);
  for (int y = 0; y < rgb.height; ++y)
    for (int x = 0; x < rgb.width; ++x) {
      const int ch = (y % 2 == 0) ? (x % 2 == 0 ? 0 : 1) : (x % 2 == 0 ? 1 : 2);
      b.data[static_cast<size_t>(y) * rgb.width + x] = rgb.data[3 * (static_cast<size_t>(y) * rgb.width + x) + ch];
    }
  return b;
}

struct PictureSet {
  std::string name;
  std::vector<Image> rgb;
};

std::vector<PictureSet> loadPictures(size_t cap) {
  std::vector<PictureSet> sets;
  const fs::path data = MUGEN_SHARED_DATA;
  auto addFiles = [&](const std::string& name, std::vector<fs::path> files) {
    std::sort(files.begin(), files.end());
    PictureSet s{name, {}};
    for (const auto& f : files) {
      if (s.rgb.size() >= cap) break;
      cv::Mat m = cv::imread(f.string(), cv::IMREAD_COLOR);
      if (!m.empty()) s.rgb.push_back(fromMat(m));
    }
    if (!s.rgb.empty()) sets.push_back(std::move(s));
  };
  // Panoptic: one frame from each of `cap` cameras (different views, as a take's set has).
  std::vector<fs::path> pano;
  std::error_code ec;
  for (const auto& cam : fs::directory_iterator(data / "panoptic-basketball" / "images", ec))
    pano.push_back(cam.path() / "000030.jpg");
  addFiles("panoptic (real, JPEG-decoded)", pano);
  std::vector<fs::path> dino;
  for (const auto& f : fs::directory_iterator(data / "middlebury" / "dinoSparseRing", ec))
    if (f.path().extension() == ".png") dino.push_back(f.path());
  addFiles("middlebury dino (real)", dino);
  if (const char* takes = std::getenv("MUGEN_CODEC_BENCH_TAKES")) {
    std::stringstream ss(takes);
    std::string dir;
    while (std::getline(ss, dir, ':')) {
      if (dir.empty()) continue;
      const TakeReader r(dir);
      PictureSet s{"take " + fs::path(dir).filename().string(), {}};
      for (uint32_t f = 0; f < r.frameCount() && s.rgb.size() < cap; ++f)
        for (size_t c = 0; c < r.cameraCount() && s.rgb.size() < cap; ++c)
          if (auto img = r.readImage(f, c)) s.rgb.push_back(toRgb8(*img));
      if (!s.rgb.empty()) sets.push_back(std::move(s));
    }
  }
  return sets;
}

// ---- peers: PNG and FFV1 ----------------------------------------------------------------------

struct PngBuf {
  const Bytes* in = nullptr;
  size_t pos = 0;
  Bytes* out = nullptr;
};

Bytes pngEncode(const Image& img, int level, int filters) {
  Bytes out;
  PngBuf buf{nullptr, 0, &out};
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  if (setjmp(png_jmpbuf(png))) throw Error("png", "encode failed");
  png_set_write_fn(png, &buf, [](png_structp p, png_bytep d, size_t n) {
    auto* b = static_cast<PngBuf*>(png_get_io_ptr(p));
    b->out->insert(b->out->end(), d, d + n);
  }, nullptr);
  const int ch = bytesPerPixel(img.format);
  png_set_IHDR(png, info, img.width, img.height, 8, ch == 3 ? PNG_COLOR_TYPE_RGB : PNG_COLOR_TYPE_GRAY,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_compression_level(png, level);
  png_set_filter(png, 0, filters);
  png_write_info(png, info);
  for (int y = 0; y < img.height; ++y)
    png_write_row(png, const_cast<png_bytep>(&img.data[static_cast<size_t>(y) * img.width * ch]));
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return out;
}

Bytes pngDecode(const Bytes& in, const Image& like) {
  PngBuf buf{&in, 0, nullptr};
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  if (setjmp(png_jmpbuf(png))) throw Error("png", "decode failed");
  png_set_read_fn(png, &buf, [](png_structp p, png_bytep d, size_t n) {
    auto* b = static_cast<PngBuf*>(png_get_io_ptr(p));
    if (b->pos + n > b->in->size()) png_error(p, "short");
    std::memcpy(d, b->in->data() + b->pos, n);
    b->pos += n;
  });
  png_read_info(png, info);
  const size_t row = static_cast<size_t>(like.width) * bytesPerPixel(like.format);
  Bytes out(row * like.height);
  for (int y = 0; y < like.height; ++y) png_read_row(png, &out[y * row], nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  return out;
}

// One FFV1 encoder and decoder per picture size and format (version 3, range coder), one thread.
class Ffv1 {
 public:
  Ffv1(const Image& like) : rgb_(like.format == PixelFormat::kRgb8) {
    const AVCodec* enc = avcodec_find_encoder(AV_CODEC_ID_FFV1);
    const AVCodec* dec = avcodec_find_decoder(AV_CODEC_ID_FFV1);
    if (!enc || !dec) throw Error("libavcodec", "no FFV1");
    e_ = avcodec_alloc_context3(enc);
    e_->width = like.width;
    e_->height = like.height;
    e_->pix_fmt = rgb_ ? AV_PIX_FMT_0RGB32 : AV_PIX_FMT_GRAY8;  // FFV1 takes 8-bit RGB as packed B G R 0
    e_->time_base = {1, 30};
    e_->gop_size = 1;
    e_->level = 3;
    e_->thread_count = 1;
    av_opt_set_int(e_->priv_data, "coder", 1, 0);
    av_opt_set_int(e_->priv_data, "context", 0, 0);
    if (avcodec_open2(e_, enc, nullptr) < 0) throw Error("libavcodec", "cannot open the FFV1 encoder");
    d_ = avcodec_alloc_context3(dec);
    d_->width = like.width;
    d_->height = like.height;
    d_->thread_count = 1;
    d_->extradata = static_cast<uint8_t*>(av_mallocz(e_->extradata_size + AV_INPUT_BUFFER_PADDING_SIZE));
    std::memcpy(d_->extradata, e_->extradata, e_->extradata_size);
    d_->extradata_size = e_->extradata_size;
    if (avcodec_open2(d_, dec, nullptr) < 0) throw Error("libavcodec", "cannot open the FFV1 decoder");
    frame_ = av_frame_alloc();
    pkt_ = av_packet_alloc();
  }
  ~Ffv1() {
    av_frame_free(&frame_);
    av_packet_free(&pkt_);
    avcodec_free_context(&e_);
    avcodec_free_context(&d_);
  }
  Bytes encode(const Image& img) {
    frame_->format = e_->pix_fmt;
    frame_->width = img.width;
    frame_->height = img.height;
    av_frame_get_buffer(frame_, 0);
    const size_t w = static_cast<size_t>(img.width);
    for (int y = 0; y < img.height; ++y) {
      const uint8_t* s = &img.data[y * w * (rgb_ ? 3 : 1)];
      if (!rgb_) {
        std::memcpy(frame_->data[0] + y * frame_->linesize[0], s, w);
        continue;
      }
      uint8_t* d = frame_->data[0] + y * frame_->linesize[0];
      for (size_t x = 0; x < w; ++x) d[4 * x] = s[3 * x + 2], d[4 * x + 1] = s[3 * x + 1], d[4 * x + 2] = s[3 * x], d[4 * x + 3] = 0;
    }
    frame_->pts = pts_++;
    if (avcodec_send_frame(e_, frame_) < 0 || avcodec_receive_packet(e_, pkt_) < 0)
      throw Error("libavcodec", "FFV1 encode failed");
    Bytes out(pkt_->data, pkt_->data + pkt_->size);
    av_packet_unref(pkt_);
    av_frame_unref(frame_);
    return out;
  }
  Bytes decode(const Bytes& in, const Image& like) {
    pkt_->data = const_cast<uint8_t*>(in.data());
    pkt_->size = static_cast<int>(in.size());
    if (avcodec_send_packet(d_, pkt_) < 0 || avcodec_receive_frame(d_, frame_) < 0)
      throw Error("libavcodec", "FFV1 decode failed");
    const size_t w = static_cast<size_t>(like.width);
    Bytes out(w * like.height * (rgb_ ? 3 : 1));
    for (int y = 0; y < like.height; ++y) {
      uint8_t* d = &out[y * w * (rgb_ ? 3 : 1)];
      if (!rgb_) {
        std::memcpy(d, frame_->data[0] + y * frame_->linesize[0], w);
        continue;
      }
      const uint8_t* s = frame_->data[0] + y * frame_->linesize[0];
      for (size_t x = 0; x < w; ++x) d[3 * x] = s[4 * x + 2], d[3 * x + 1] = s[4 * x + 1], d[3 * x + 2] = s[4 * x];
    }
    av_frame_unref(frame_);
    pkt_->data = nullptr;
    pkt_->size = 0;
    return out;
  }

 private:
  bool rgb_;
  AVCodecContext* e_ = nullptr;
  AVCodecContext* d_ = nullptr;
  AVFrame* frame_ = nullptr;
  AVPacket* pkt_ = nullptr;
  int64_t pts_ = 0;
};

// ---- the comparison ---------------------------------------------------------------------------

struct Candidate {
  std::string name;
  // Encodes img; returns the stored bytes. decode returns the image bytes.
  std::function<Bytes(const Image&)> encode;
  std::function<Bytes(const Bytes&, const Image&)> decode;
};

std::vector<Candidate> candidates(std::shared_ptr<Ffv1>* ffv1) {
  std::vector<Candidate> c;
  for (const char* name : {"zstd:1", "zstd+left:1", "zstd+up:1", "zstd:3", "zstd+left:3", "lz4", "lz4+left",
                           "lz4+up"}) {
    FrameEncoding e;
    parseFrameEncoding(name, &e);
    c.push_back({name,
                 [e](const Image& img) {
                   EncodedFrame f = encodeFrame(img, e);
                   return f.encoding.codec == FrameCodec::kRaw ? img.data : f.bytes;  // raw: stored as is
                 },
                 [e](const Bytes& b, const Image& like) {
                   if (b.size() == like.data.size()) return like.data;
                   Image out{like.width, like.height, like.format, {}};
                   decodeFramePayload(e.codec, e.filter, b.data(), b.size(), &out, "codec_bench");
                   return out.data;
                 }});
  }
  c.push_back({"png:1 none", [](const Image& i) { return pngEncode(i, 1, PNG_FILTER_NONE); }, pngDecode});
  c.push_back({"png:1 sub (left)", [](const Image& i) { return pngEncode(i, 1, PNG_FILTER_SUB); }, pngDecode});
  c.push_back({"png:1 up", [](const Image& i) { return pngEncode(i, 1, PNG_FILTER_UP); }, pngDecode});
  c.push_back({"png:6 adaptive", [](const Image& i) { return pngEncode(i, 6, PNG_ALL_FILTERS); }, pngDecode});
  c.push_back({"ffv1 (median prediction)", [ffv1](const Image& i) {
                 if (!*ffv1) *ffv1 = std::make_shared<Ffv1>(i);
                 return (*ffv1)->encode(i);
               },
               [ffv1](const Bytes& b, const Image& like) { return (*ffv1)->decode(b, like); }});
  return c;
}

void runOne(const std::string& set, const char* format, const std::vector<Image>& pics) {
  std::shared_ptr<Ffv1> ffv1;
  uint64_t raw = 0;
  for (const auto& p : pics) raw += p.data.size();
  std::printf("\n%s, %s: %zu pictures %dx%d, %.1f MB raw\n", set.c_str(), format, pics.size(), pics[0].width,
              pics[0].height, raw / 1e6);
  std::printf("| codec | stored / raw | encode MB/s | decode MB/s |\n|---|---|---|---|\n");
  for (const auto& c : candidates(&ffv1)) {
    uint64_t stored = 0;
    double te = 0, td = 0;
    for (const auto& p : pics) {
      const double t0 = now();
      const Bytes b = c.encode(p);
      const double t1 = now();
      const Bytes d = c.decode(b, p);
      const double t2 = now();
      if (d != p.data) throw Error(set + ", " + format, c.name + " did not decode to the same bytes");
      stored += b.size();
      te += t1 - t0;
      td += t2 - t1;
    }
    std::printf("| %s | %.1f %% | %.0f | %.0f |\n", c.name.c_str(), 100.0 * stored / raw, raw / te / 1e6,
                raw / td / 1e6);
    std::fflush(stdout);
  }
}

}  // namespace

int main() {
  try {
    const char* capv = std::getenv("MUGEN_CODEC_BENCH_IMAGES");
    const size_t cap = capv ? static_cast<size_t>(std::atoi(capv)) : 16;
    const auto sets = loadPictures(cap);
    if (sets.empty()) {
      std::printf("codec_bench: no pictures (../shared/data absent and MUGEN_CODEC_BENCH_TAKES unset): skipped\n");
      return 0;
    }
    for (const auto& s : sets) {
      std::vector<Image> mono, bayer;
      for (const auto& i : s.rgb) mono.push_back(toMono(i)), bayer.push_back(toBayer(i));
      runOne(s.name, "RGB8", s.rgb);
      runOne(s.name, "Mono8", mono);
      runOne(s.name, "BayerRG8", bayer);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "codec_bench: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
