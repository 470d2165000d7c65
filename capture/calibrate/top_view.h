// A picture of a rig seen from above, for the calibration report: the capture volume shaded by
// how many cameras see each of its columns whole, every camera's position, viewing direction and
// the footprint of its picture on the floor.
#pragma once

#include <string>

#include "core/rig.h"

namespace mugen::calib {

// Writes a PNG (atomically). Without a capture volume in the rig, one around the cameras' aim
// is not invented: only the cameras and footprints are drawn. Throws mugen::Error on failure.
void writeRigTopView(const Rig& rig, const std::string& png_path, int size_px = 900);

// How many of the rig's cameras see the whole column (x, y) of the volume (every sampled height).
int camerasSeeingColumn(const Rig& rig, const Eigen::AlignedBox3d& volume, double x, double y);

}  // namespace mugen::calib
