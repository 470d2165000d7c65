// GigE Vision and USB3 Vision cameras through Aravis (GenICam). Opened by serial (discovery),
// by address (no discovery) or by Aravis device id; every stream parameter is set explicitly,
// since a camera keeps the register values the previous client left behind.
#pragma once

#include <memory>

#include "capture/camera/camera.h"
#include "capture/config/studio_config.h"

namespace mugen::capture {

// Throws mugen::Error naming the camera (name and serial/address) and why it cannot be used.
// `fps` is the studio frame rate (free-running cameras are set to it).
std::unique_ptr<CameraSource> openAravisCamera(const CameraConfig& config, double fps,
                                               uint32_t camera_index);

}  // namespace mugen::capture
