// Silhouettes stored in a take beside its frames: an import brings them from a matting tool, a
// chroma key or a benchmark, and reconstruction uses them instead of segmenting the images.
//
//   TAKE_DIR/masks/<cam>/frame_NNNNNN.png   8-bit grey, the camera's size, one per frame set
//
// take.json marks each camera that has them ("masks": true); docs/formats.md describes the files.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "core/image.h"
#include "core/take.h"

namespace mugen {

std::string takeMaskPath(const std::string& take_dir, const std::string& camera,
                         uint32_t set_index);

// Writes one camera's mask for one frame set (Mono8 of the camera's size; 0 background, 255
// foreground, values between for a soft edge), atomically. Throws mugen::Error naming the
// camera and frame set when the image does not fit.
void writeTakeMask(const std::string& take_dir, const TakeCamera& camera, uint32_t set_index,
                   const Image& mask);

// The camera's mask of one frame set as Mono8; nullopt when take.json gives the camera no masks.
// Throws mugen::Error naming the file, camera and frame set when the mask is missing, unreadable
// or of another size.
std::optional<Image> readTakeMask(const TakeReader& take, size_t camera, uint32_t set_index);

}  // namespace mugen
