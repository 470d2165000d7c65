// Helpers for the tests that write a synthetic take: the six-camera ring around a ball, the take's
// camera list from its rig, and a ball's image on black.
#pragma once

#include <cstdint>
#include <string>

#include "core/image.h"
#include "core/rig.h"
#include "core/take.h"
#include "preprocess/reconstruct/mask.h"
#include "preprocess/reconstruct/pipeline.h"
#include "tests/preprocess/reconstruct/synthetic.h"

namespace mugen::test {

// Six 320x240 cameras on a 3 m ring at 1.2 m, looking at (0, 0, 0.4), over a 1.2 x 1.2 x 1 m volume.
inline Rig ballRig(const std::string& name) {
  Rig rig;
  rig.name = name;
  rig.cameras = ringCameras(6, 3.0, 1.2, Eigen::Vector3d(0, 0, 0.4), 320, 240, 300);
  rig.capture_volume = Eigen::AlignedBox3d(Eigen::Vector3d(-0.6, -0.6, 0), Eigen::Vector3d(0.6, 0.6, 1));
  return rig;
}

// An imported 10 fps take's info with one entry per rig camera, at the camera's size.
inline TakeInfo importTakeInfo(const Rig& rig, bool masks = false) {
  TakeInfo info;
  info.source = "import";
  info.fps = 10;
  for (const Camera& c : rig.cameras) {
    TakeCamera tc;
    tc.name = c.name, tc.width = c.width, tc.height = c.height;
    tc.masks = masks;
    info.cameras.push_back(tc);
  }
  return info;
}

// Options to reconstruct the take at `take` into `out` without a progress bar.
inline reconstruct::ReconstructOptions quietOptions(const std::string& take, const std::string& out) {
  reconstruct::ReconstructOptions o;
  o.take_dir = take;
  o.out_path = out;
  o.progress = false;
  return o;
}

// An RGB8 image, black but for grey `value` where the silhouette is set.
inline Image silhouetteImage(const reconstruct::Mask& m, uint8_t value) {
  Image img;
  img.width = m.width, img.height = m.height;
  img.data.assign(img.expectedSize(), 0);
  for (size_t k = 0; k < m.data.size(); ++k)
    if (m.data[k]) img.data[3 * k] = img.data[3 * k + 1] = img.data[3 * k + 2] = value;
  return img;
}

}  // namespace mugen::test
