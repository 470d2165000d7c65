#include "capture/studio/degrade.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <random>

#include "core/error.h"

namespace mugen::studio {

namespace fs = std::filesystem;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kGamma = 2.2;  // the pictures' encoding; gains act on linear light

// A number in [0, 1) from (seed, a, b): splitmix64 of the three.
double hashUnit(uint32_t seed, uint64_t a, uint64_t b) {
  uint64_t z = (static_cast<uint64_t>(seed) << 32) ^ (a * 0x9E3779B97F4A7C15ull) ^ (b + 0x632BE59BD9B4E019ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) / static_cast<double>(1ull << 53);
}

cv::Mat wrap(Image* image) {
  MUGEN_CHECK(image->format == PixelFormat::kRgb8 && image->data.size() == image->expectedSize(),
              "record", "degradation needs a packed RGB8 image");
  return cv::Mat(image->height, image->width, CV_8UC3, image->data.data());
}

void blurAndGain(cv::Mat m, const DegradeOptions& o, double gain) {
  if (o.blur_sigma_px > 0) cv::GaussianBlur(m, m, cv::Size(0, 0), o.blur_sigma_px);
  if (gain != 1) {
    // 8-bit encoded value v scales by gain^(1/2.2) (gain in linear light), clamped at 255.
    const double f = std::pow(gain, 1 / kGamma);
    m.convertTo(m, CV_8UC3, f);
  }
}

Image fromBgr(const cv::Mat& bgr) {
  Image img;
  img.width = bgr.cols;
  img.height = bgr.rows;
  img.format = PixelFormat::kRgb8;
  img.data.resize(img.expectedSize());
  cv::Mat rgb(img.height, img.width, CV_8UC3, img.data.data());
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return img;
}

cv::Mat toBgr(const Image& rgb) {
  const cv::Mat m(rgb.height, rgb.width, CV_8UC3, const_cast<uint8_t*>(rgb.data.data()));
  cv::Mat bgr;
  cv::cvtColor(m, bgr, cv::COLOR_RGB2BGR);
  return bgr;
}

void checkRange(double v, double lo, double hi, const char* option, const char* unit) {
  MUGEN_CHECK(std::isfinite(v) && v >= lo && v <= hi, option,
              v << " is not in [" << lo << ", " << hi << "] " << unit);
}

}  // namespace

bool degrades(const DegradeOptions& o) {
  return o.blur_sigma_px > 0 || o.noise_sigma > 0 || o.exposure_spread_stops > 0 ||
         o.exposure_drift_stops > 0 || o.lossy_video;
}

void checkDegradeOptions(const DegradeOptions& o, const Rig& rig) {
  checkRange(o.blur_sigma_px, 0, 20, "record --blur", "pixels");
  checkRange(o.noise_sigma, 0, 64, "record --noise", "8-bit levels");
  checkRange(o.exposure_spread_stops, 0, 4, "record --exposure-spread", "stops");
  checkRange(o.exposure_drift_stops, 0, 4, "record --exposure-drift", "stops");
  MUGEN_CHECK(std::isfinite(o.exposure_period_s) && o.exposure_period_s > 0,
              "record --exposure-period", o.exposure_period_s << " s must be > 0");
  if (o.lossy_video)
    for (const Camera& c : rig.cameras)
      MUGEN_CHECK(c.width % 2 == 0 && c.height % 2 == 0, "record --lossy-video",
                  "camera " << c.name << " is " << c.width << " x " << c.height
                            << ": 4:2:0 video needs an even width and height");
}

double exposureGain(const DegradeOptions& o, size_t camera, double t) {
  const double u = 2 * hashUnit(o.seed, camera, 1) - 1;
  const double phase = 2 * kPi * hashUnit(o.seed, camera, 2);
  const double stops = o.exposure_spread_stops * u +
                       o.exposure_drift_stops * std::sin(2 * kPi * t / o.exposure_period_s + phase);
  return std::exp2(stops);
}

void degradeImage(Image* image, const DegradeOptions& o, size_t camera, uint32_t frame, double t) {
  cv::Mat m = wrap(image);
  blurAndGain(m, o, exposureGain(o, camera, t));
  if (o.noise_sigma > 0) {
    std::mt19937 rng(static_cast<uint32_t>(hashUnit(o.seed, camera + 1000, frame) * 4294967296.0));
    std::normal_distribution<float> n(0.f, static_cast<float>(o.noise_sigma));
    for (uint8_t& v : image->data) {
      const float x = static_cast<float>(v) + n(rng);
      v = static_cast<uint8_t>(std::clamp(std::lround(x), 0l, 255l));
    }
  }
}

void degradePlate(Image* image, const DegradeOptions& o, size_t camera, double t) {
  blurAndGain(wrap(image), o, exposureGain(o, camera, t));
}

struct LossyVideo::Impl {
  std::vector<std::string> paths;
  std::vector<cv::VideoWriter> writers;
  std::vector<cv::VideoCapture> readers;
  std::vector<uint64_t> read_count;
};

namespace {

cv::VideoWriter openH264(const std::string& path, int width, int height, double fps) {
  cv::VideoWriter w(path, cv::CAP_FFMPEG, cv::VideoWriter::fourcc('a', 'v', 'c', '1'), fps,
                    cv::Size(width, height), true);
  MUGEN_CHECK(w.isOpened(), "record --lossy-video " + path,
              "OpenCV's FFmpeg back end cannot write H.264 (avc1) here");
  return w;
}

}  // namespace

LossyVideo::LossyVideo(const std::string& dir, const Rig& rig, double fps)
    : impl_(std::make_unique<Impl>()) {
  fs::create_directories(dir);
  for (const Camera& c : rig.cameras) {
    impl_->paths.push_back((fs::path(dir) / (c.name + ".mp4")).string());
    impl_->writers.push_back(openH264(impl_->paths.back(), c.width, c.height, fps));
  }
  impl_->read_count.assign(rig.cameras.size(), 0);
}

LossyVideo::~LossyVideo() {
  impl_->writers.clear();
  impl_->readers.clear();
  std::error_code ec;
  for (const std::string& p : impl_->paths) fs::remove(p, ec);
}

void LossyVideo::write(size_t camera, const Image& rgb) { impl_->writers.at(camera).write(toBgr(rgb)); }

void LossyVideo::finishWriting() {
  for (cv::VideoWriter& w : impl_->writers) w.release();
  for (const std::string& p : impl_->paths) {
    impl_->readers.emplace_back(p, cv::CAP_FFMPEG);
    MUGEN_CHECK(impl_->readers.back().isOpened(), "record --lossy-video " + p,
                "cannot open the H.264 video just written");
  }
}

Image LossyVideo::read(size_t camera) {
  cv::Mat bgr;
  const bool ok = impl_->readers.at(camera).read(bgr);
  MUGEN_CHECK(ok && !bgr.empty(), "record --lossy-video " + impl_->paths[camera],
              "the video ends after " << impl_->read_count[camera] << " frames");
  ++impl_->read_count[camera];
  return fromBgr(bgr);
}

Image h264RoundTrip(const Image& rgb, const std::string& dir, const std::string& name) {
  fs::create_directories(dir);
  const std::string path = (fs::path(dir) / (name + ".mp4")).string();
  {
    cv::VideoWriter w = openH264(path, rgb.width, rgb.height, 1);
    w.write(toBgr(rgb));
  }
  cv::VideoCapture cap(path, cv::CAP_FFMPEG);
  cv::Mat bgr;
  const bool ok = cap.isOpened() && cap.read(bgr) && !bgr.empty();
  cap.release();
  std::error_code ec;
  fs::remove(path, ec);
  MUGEN_CHECK(ok, "record --lossy-video " + path, "cannot read back the H.264 frame just written");
  return fromBgr(bgr);
}

}  // namespace mugen::studio
