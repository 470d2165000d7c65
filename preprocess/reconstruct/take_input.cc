#include "preprocess/reconstruct/take_input.h"

#include "core/error.h"
#include "core/take.h"
#include "core/take_masks.h"

namespace mugen::reconstruct {

std::string frameWhere(uint32_t frame) { return "frame " + std::to_string(frame); }
std::string cameraWhere(uint32_t frame, const std::string& cam) {
  return frameWhere(frame) + " camera " + cam;
}

// The take's cameras in the take's order, each with its calibration from the rig; every
// disagreement between the two is an error naming the camera. Rig cameras the take did not
// record are left out.
Rig alignRig(const TakeReader& take) {
  const Rig& rig = take.rig();
  const TakeInfo& info = take.info();
  const std::string where = take.dir() + "/rig.json";
  MUGEN_CHECK(!info.cameras.empty(), take.dir() + "/take.json", "the take lists no cameras");
  Rig out;
  out.name = rig.name;
  out.capture_volume = rig.capture_volume;
  for (const TakeCamera& tc : info.cameras) {
    const Camera* cam = rig.find(tc.name);
    MUGEN_CHECK(cam, where + " camera " + tc.name, "recorded in the take but not in its rig");
    MUGEN_CHECK(cam->width == tc.width && cam->height == tc.height, where + " camera " + tc.name,
                "rig says " << cam->width << "x" << cam->height << ", the take recorded "
                            << tc.width << "x" << tc.height);
    out.cameras.push_back(*cam);
  }
  return out;
}

namespace {

Image checkedRgb(const std::optional<Image>& img, const Camera& cam, const std::string& where) {
  MUGEN_CHECK(img.has_value(), where, "image missing from the frame set");
  MUGEN_CHECK(img->width == cam.width && img->height == cam.height, where,
              "image is " << img->width << "x" << img->height << ", the rig's camera is "
                          << cam.width << "x" << cam.height);
  MUGEN_CHECK(img->data.size() == img->expectedSize(), where,
              "image has " << img->data.size() << " bytes, " << img->expectedSize()
                           << " expected for " << pixelFormatName(img->format));
  return img->format == PixelFormat::kRgb8 ? *img : toRgb8(*img);
}

}  // namespace

// Cameras whose take holds masks use them (method "mask") unless the config names a method for
// them; a camera the config sends to "mask" must have them.
void useTakeMasks(const TakeReader& take, const Rig& rig, ReconstructConfig* config) {
  for (size_t c = 0; c < rig.cameras.size(); ++c) {
    const std::string& name = rig.cameras[c].name;
    SegmentParams sp = config->segmentFor(name);
    const bool has = take.info().cameras[c].masks;
    if (has && !sp.method_given) {
      sp.method = SegmentParams::Method::kMask;
      config->camera_segment[name] = sp;
    }
    MUGEN_CHECK(has || sp.method != SegmentParams::Method::kMask, take.dir() + "/take.json",
                "camera " << name << ": segmentation method \"mask\" but the take has no masks "
                                     "for it (import --camera NAME=...,mask=PATTERN brings them)");
  }
}

// Frame f's images (RGB8), the take's plates and, for the cameras segmented by mask, its masks.
FrameInput readFrame(const TakeReader& take, const Rig& rig, const ReconstructConfig& config,
                     const std::vector<Image>& plates, uint32_t f) {
  FrameInput in;
  in.frame = f;
  in.timestamp = f / take.info().fps;
  const auto set = take.readSet(f);
  MUGEN_CHECK(set.size() == rig.cameras.size(), frameWhere(f),
              "frame set has " << set.size() << " images for " << rig.cameras.size()
                               << " cameras");
  for (size_t c = 0; c < set.size(); ++c)
    in.images.push_back(checkedRgb(set[c], rig.cameras[c], cameraWhere(f, rig.cameras[c].name)));
  in.plates = plates;
  in.masks.resize(set.size());
  for (size_t c = 0; c < set.size(); ++c)
    if (config.segmentFor(rig.cameras[c].name).method == SegmentParams::Method::kMask)
      in.masks[c] = *readTakeMask(take, c, f);
  return in;
}

// The take's background plates (RGB8), read once; a camera whose method needs one and has none
// fails here.
std::vector<Image> readPlates(const TakeReader& take, const Rig& rig,
                              const ReconstructConfig& config) {
  std::vector<Image> plates(rig.cameras.size());
  for (size_t c = 0; c < rig.cameras.size(); ++c) {
    const Camera& cam = rig.cameras[c];
    const auto plate = take.background(c);
    const bool needed =
        config.segmentFor(cam.name).method == SegmentParams::Method::kBackground;
    if (!plate) {
      MUGEN_CHECK(!needed, take.dir() + "/background/" + cam.name + ".png",
                  "camera " << cam.name << " has no background plate, which segmentation "
                            "method \"background\" needs");
      continue;
    }
    plates[c] = checkedRgb(plate, cam, "camera " + cam.name + " background plate");
  }
  return plates;
}

}  // namespace mugen::reconstruct
