// The monitor's pictures, drawn on the processor so the window and the headless run show the
// same thing: the hull panel (surface voxels splatted with a depth buffer, seen from an orbiting
// viewpoint, with the capture volume's edges and the floor) and the whole view (a tile per camera
// with its silhouette tinted over it and its warnings, the hull panel beside them).
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "capture/monitor/camera_view.h"
#include "capture/monitor/hull.h"
#include "core/image.h"

namespace mugen::capture::monitor {

// azimuth_rad: the viewpoint's angle about the volume's vertical axis.
Image renderHull(const HullResult& hull, const Eigen::AlignedBox3d& volume, double voxel_m, double azimuth_rad,
                 int width, int height);

// Tiles in rows of four at tile_width (height from the camera's aspect), the hull panel to the
// right, `caption` along the bottom.
Image composeMonitor(const std::vector<CameraView>& views, const Image& hull_panel, const std::string& caption,
                     int tile_width = 256);

// PNG, written to a temporary name and renamed.
void writePng(const Image& rgb, const std::string& path);

}  // namespace mugen::capture::monitor
