#include "capture/camera/open_camera.h"

#include "capture/aravis/aravis_camera.h"
#include "capture/aravis/aravis_system.h"
#include "capture/v4l2/v4l2_camera.h"
#include "core/error.h"

namespace mugen::capture {

std::unique_ptr<CameraSource> openCamera(const StudioConfig& studio, size_t i) {
  MUGEN_CHECK(i < studio.cameras.size(), studio.path, "camera index " << i << " out of range");
  const CameraConfig& c = studio.cameras[i];
  if (c.backend == "v4l2") return openV4l2Camera(c, studio.fps);
  aravis::configureInterfaces(studio.interfaces, studio.discovery);
  return openAravisCamera(c, studio.fps, static_cast<uint32_t>(i));
}

}  // namespace mugen::capture
