// Silhouettes: the performer's pixels in one camera image, found against that camera's
// background plate (or, for a dark backdrop without a plate, by brightness), then cleaned up;
// or taken from the masks a take brought with it.
#pragma once

#include <string>

#include "core/image.h"
#include "preprocess/reconstruct/config.h"
#include "preprocess/reconstruct/mask.h"

namespace mugen::reconstruct {

struct SegmentStats {
  size_t foreground_px = 0;     // after clean-up
  int components_dropped = 0;   // small foreground specks removed
  int holes_filled = 0;
};

// `image` and `plate` must be RGB8 of the same size (plate may be null for kThreshold).
// Throws mugen::Error naming `where` (frame and camera) when they are not.
Mask segment(const Image& image, const Image* plate, const SegmentParams& params,
             const std::string& where, SegmentStats* stats = nullptr);

// Method kMask: a mask the take brought (Mono8, 0..255) as a silhouette, thresholded at 128 and
// not cleaned up. Throws mugen::Error naming `where` when its format or size is wrong.
Mask silhouetteFromMask(const Image& mask, int width, int height, const std::string& where,
                        SegmentStats* stats = nullptr);

// The raw per-pixel decision of the background test, before any clean-up. RGB in 0..1.
bool differsFromPlate(const float rgb[3], const float plate[3], const SegmentParams& params);

// Morphology, small components and holes, in the order SegmentParams describes.
void cleanMask(Mask* mask, const SegmentParams& params, SegmentStats* stats = nullptr);

}  // namespace mugen::reconstruct
