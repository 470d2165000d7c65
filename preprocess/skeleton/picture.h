// A picture of a skeleton drawn over its mesh from two views (front: looking along +Y, side:
// looking along -X), orthographic, on the CPU (OpenCV raster, no GL), as a PNG. For checking a
// frame's skeleton by eye and for the export command.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/mesh.h"
#include "core/skeleton.h"

namespace mugen::skeleton {

struct PictureOptions {
  int view_height_px = 600;  // each view; the picture is two views side by side
  int margin_px = 20;
};

// PNG bytes. The mesh may be empty (skeleton alone).
std::vector<uint8_t> skeletonPicturePng(const Mesh& mesh, const Skeleton& skeleton,
                                        const PictureOptions& options = {});
// Written atomically. Throws mugen::Error naming the path.
void writeSkeletonPicture(const std::string& path, const Mesh& mesh, const Skeleton& skeleton,
                          const PictureOptions& options = {});

}  // namespace mugen::skeleton
