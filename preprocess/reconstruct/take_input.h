#pragma once
// What reconstruction reads from a take: its rig in the take's camera order, the cameras'
// segmentation methods as the take's masks decide them, the background plates and one frame's
// images. Shared by the whole-take pipeline and the follower of a growing take.
#include <cstdint>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/rig.h"
#include "preprocess/reconstruct/config.h"
#include "preprocess/reconstruct/pipeline.h"

namespace mugen {
class TakeReader;
}

namespace mugen::reconstruct {

// "frame F" and "frame F camera NAME", the places errors name.
std::string frameWhere(uint32_t frame);
std::string cameraWhere(uint32_t frame, const std::string& cam);

// The take's cameras in the take's order, each with its calibration from the rig; every
// disagreement between the two is an error naming the camera.
Rig alignRig(const TakeReader& take);

// Cameras whose take holds masks are segmented by them unless the config names a method; a
// camera the config sends to "mask" must have them.
void useTakeMasks(const TakeReader& take, const Rig& rig, ReconstructConfig* config);

// The background plates (RGB8, empty where a camera has none and its method needs none).
std::vector<Image> readPlates(const TakeReader& take, const Rig& rig, const ReconstructConfig& config);

// Frame f's images (RGB8), the plates and the masks of the cameras segmented by mask.
FrameInput readFrame(const TakeReader& take, const Rig& rig, const ReconstructConfig& config,
                     const std::vector<Image>& plates, uint32_t f);

}  // namespace mugen::reconstruct
