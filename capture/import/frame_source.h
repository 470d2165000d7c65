// One camera's frames for `mugen-capture import`: a video file, or an image sequence named by a
// printf pattern (`images/1/%06d.jpg`), read strictly in order. The same reader brings colour
// frames, background frames and masks (grey).
#pragma once

#include <cstdint>
#include <string>

#include <opencv2/core/mat.hpp>
#include <opencv2/videoio.hpp>

namespace mugen::importer {

struct SourceProbe {
  uint64_t frames = 0;  // decodable frames from the first one, in order
  int width = 0, height = 0;
  double fps = 0;       // the video's, 0 for an image sequence
};

class FrameSource {
 public:
  // `where` names the owner in errors ("camera 3"); `grey` reads one channel (masks).
  FrameSource(std::string where, std::string path, bool grey);

  // A path with one %d / %0Nd conversion is an image sequence.
  static bool isPattern(const std::string& path);

  bool isSequence() const { return sequence_; }
  const std::string& path() const { return path_; }
  // "camera 3: images/3/%06d.jpg", the prefix of every error about this source.
  std::string where() const { return where_ + ": " + path_; }
  // The file of source frame k (its index counted from the sequence's first file); the video
  // itself for a video.
  std::string file(uint64_t k) const;

  // Decodes every frame once: the true count (containers' counts are estimates), the size, and
  // that no frame changes size. A sequence ends at its first missing file.
  SourceProbe probe() const;
  // The next frame (BGR or grey, 8-bit); false past the end.
  bool read(cv::Mat* out);

 private:
  bool readFile(uint64_t k, cv::Mat* out) const;

  std::string where_, path_;
  bool grey_ = false, sequence_ = false;
  uint64_t first_index_ = 0;  // a sequence's first file number (the lowest of 0..4 that exists)
  uint64_t next_ = 0;
  cv::VideoCapture cap_;
};

}  // namespace mugen::importer
