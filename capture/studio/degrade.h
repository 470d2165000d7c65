// What real cameras do to a picture that the virtual studio's renderer does not: lens blur,
// sensor noise after the lens, exposure that differs between cameras and drifts over time, and
// lossy video (an H.264 round trip). `record` applies these to every frame before the take
// stores it, so that the ground truth stays exact while the pictures look like real footage.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/rig.h"

namespace mugen::studio {

struct DegradeOptions {
  double blur_sigma_px = 0;          // lens blur: Gaussian, standard deviation in pixels
  double noise_sigma = 0;            // sensor noise after the blur, 8-bit levels
  double exposure_spread_stops = 0;  // camera c's fixed gain: 2^(s u_c) stops, u_c in [-1, 1]
  double exposure_drift_stops = 0;   // plus a slow swing over time, amplitude in stops ...
  double exposure_period_s = 10;     // ... with this period and a phase of each camera's own
  bool lossy_video = false;          // H.264 round trip of each camera's frames
  uint32_t seed = 1;
};

// True when any option changes the pictures.
bool degrades(const DegradeOptions& o);

// Throws mugen::Error naming the option ("record --blur", ...) for a negative, non-finite or
// too large value, or (lossy video) a camera whose image size is odd (4:2:0 video needs even).
void checkDegradeOptions(const DegradeOptions& o, const Rig& rig);

// Camera c's exposure gain at time t (linear light; 1 without exposure options).
double exposureGain(const DegradeOptions& o, size_t camera, double t);

// Blur, exposure gain and noise of one RGB8 frame of camera c at frame index `frame`, time t.
// The noise is seeded by (seed, camera, frame): the same options give the same pictures.
void degradeImage(Image* image, const DegradeOptions& o, size_t camera, uint32_t frame, double t);

// A background plate: the blur and the camera's gain at time t, no noise (a plate is the
// median of many exposures, where noise averages out).
void degradePlate(Image* image, const DegradeOptions& o, size_t camera, double t);

// Lossy video for a whole take: every camera's frames are written, in order, to an H.264 file
// (OpenCV's FFmpeg writer: libx264 at its default CRF 23, yuv420p) in `dir`, and read back in
// order once all are written. The files are removed with the object.
class LossyVideo {
 public:
  LossyVideo(const std::string& dir, const Rig& rig, double fps);
  ~LossyVideo();
  LossyVideo(const LossyVideo&) = delete;
  LossyVideo& operator=(const LossyVideo&) = delete;

  void write(size_t camera, const Image& rgb);
  // Closes the encoders; reading starts at frame 0.
  void finishWriting();
  // Camera c's next decoded frame (RGB8). Throws mugen::Error naming the file when the video
  // ends early or cannot be read.
  Image read(size_t camera);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// One image through the same H.264 round trip (a single-frame video), e.g. a plate.
Image h264RoundTrip(const Image& rgb, const std::string& dir, const std::string& name);

}  // namespace mugen::studio
