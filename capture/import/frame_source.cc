#include "capture/import/frame_source.h"

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace mugen::importer {

namespace fs = std::filesystem;

namespace {

// Position and length of the pattern's one %d or %0Nd; npos when there is none.
std::pair<size_t, size_t> conversion(const std::string& p) {
  for (size_t i = 0; i < p.size(); ++i) {
    if (p[i] != '%') continue;
    size_t j = i + 1;
    while (j < p.size() && std::isdigit(static_cast<unsigned char>(p[j]))) ++j;
    if (j < p.size() && p[j] == 'd' && j - i - 1 <= 2) return {i, j - i + 1};
  }
  return {std::string::npos, 0};
}

}  // namespace

bool FrameSource::isPattern(const std::string& path) {
  return conversion(path).first != std::string::npos;
}

FrameSource::FrameSource(std::string where, std::string path, bool grey)
    : where_(std::move(where)), path_(std::move(path)), grey_(grey) {
  sequence_ = isPattern(path_);
  if (sequence_) {
    const std::string rest = path_.substr(conversion(path_).first + conversion(path_).second);
    MUGEN_CHECK(!isPattern(rest), this->where(), "an image pattern has one %d or %0Nd, not two");
    // As FFmpeg's image2 reader: the sequence starts at the lowest of 0..4 that exists.
    bool found = false;
    for (uint64_t k = 0; k <= 4 && !found; ++k) {
      first_index_ = k;
      found = fs::is_regular_file(file(0));
    }
    if (!found) first_index_ = 0;
    MUGEN_CHECK(found, this->where(),
                "no image of the sequence exists (tried numbers 0 to 4, e.g. " << file(0) << ")");
  } else {
    MUGEN_CHECK(fs::is_regular_file(path_), this->where(), "video file does not exist");
    cap_.open(path_, cv::CAP_FFMPEG);
    MUGEN_CHECK(cap_.isOpened(), this->where(),
                "cannot open video (OpenCV's FFmpeg back end does not read it)");
  }
}

std::string FrameSource::file(uint64_t k) const {
  if (!sequence_) return path_;
  const auto [at, len] = conversion(path_);
  const std::string spec = path_.substr(at, len);
  char num[64];
  std::snprintf(num, sizeof num, spec.c_str(), static_cast<int>(first_index_ + k));
  return path_.substr(0, at) + num + path_.substr(at + len);
}

bool FrameSource::readFile(uint64_t k, cv::Mat* out) const {
  const std::string f = file(k);
  if (!fs::is_regular_file(f)) return false;
  *out = cv::imread(f, grey_ ? cv::IMREAD_GRAYSCALE : cv::IMREAD_COLOR);
  MUGEN_CHECK(!out->empty(), where(), "frame " << k << ": cannot read image " << f);
  return true;
}

bool FrameSource::read(cv::Mat* out) {
  if (sequence_) {
    if (!readFile(next_, out)) return false;
  } else {
    cv::Mat m;
    if (!cap_.read(m)) return false;
    if (grey_ && m.channels() == 3)
      cv::cvtColor(m, *out, cv::COLOR_BGR2GRAY);
    else if (grey_ && m.channels() == 4)
      cv::cvtColor(m, *out, cv::COLOR_BGRA2GRAY);
    else
      *out = m;
  }
  if (out->depth() != CV_8U) out->convertTo(*out, CV_8U, out->depth() == CV_16U ? 1.0 / 257 : 1.0);
  ++next_;
  return true;
}

SourceProbe FrameSource::probe() const {
  FrameSource again(where_, path_, grey_);
  SourceProbe p;
  if (!sequence_) p.fps = again.cap_.get(cv::CAP_PROP_FPS);
  cv::Mat m;
  while (again.read(&m)) {
    if (p.frames == 0) {
      p.width = m.cols;
      p.height = m.rows;
    }
    MUGEN_CHECK(m.cols == p.width && m.rows == p.height, where(),
                "frame " << p.frames << (sequence_ ? " (" + file(p.frames) + ")" : std::string())
                         << " is " << m.cols << "x" << m.rows << ", frame 0 was " << p.width
                         << "x" << p.height);
    ++p.frames;
  }
  MUGEN_CHECK(p.frames > 0, where(), "no frame could be decoded");
  return p;
}

}  // namespace mugen::importer
