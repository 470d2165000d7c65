// Opens the camera a studio config entry names, through its backend.
#pragma once

#include <memory>

#include "capture/camera/camera.h"
#include "capture/config/studio_config.h"

namespace mugen::capture {

std::unique_ptr<CameraSource> openCamera(const StudioConfig& studio, size_t camera_index);

}  // namespace mugen::capture
