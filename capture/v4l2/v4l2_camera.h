// UVC cameras through V4L2: format negotiation (YUYV or MJPEG at the configured size and rate),
// mmap streaming, conversion to RGB8 through v4l2::toRgb.
#pragma once

#include <memory>

#include "capture/camera/camera.h"
#include "capture/config/studio_config.h"

namespace mugen::capture {

// Throws mugen::Error naming the camera and device when it is missing or cannot stream.
std::unique_ptr<CameraSource> openV4l2Camera(const CameraConfig& config, double fps);

}  // namespace mugen::capture
