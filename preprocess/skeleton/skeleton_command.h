// `mugen-preprocess skeleton CLIP --out DIR`: writes each frame's skeleton as JSON (core toJson,
// plus the frame's counts) and, with --png, a picture of it over the mesh from two views. With
// --recompute the skeletons are thinned again from the frames' stored volumes (and the clip is
// left as it is). exportSkeletons() is also what `mugen-preprocess export --skeleton` calls.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "preprocess/skeleton/skeleton_from_volume.h"

namespace CLI {
class App;
}

namespace mugen::skeleton {

struct ExportSkeletonOptions {
  std::string clip;
  std::string out;
  bool pictures = false;
  bool recompute = false;
  int first = 0, last = -1;  // frame range, inclusive; last -1: to the end
  SkeletonOptions skeleton;
  std::string report;
};

// Writes DIR/frame_NNNNNN.skeleton.json (+ .png) per frame and DIR/skeletons.json (per-frame
// counts). Returns the report (also written to options.report). Throws mugen::Error.
nlohmann::json exportSkeletons(const ExportSkeletonOptions& options);

// The JSON for one frame: {"frame", "source_frame", "timestamp", "skeleton": toJson(...),
// "parts", "endpoints", "junctions", "loops", "components"}.
nlohmann::json frameSkeletonJson(const Skeleton& s, uint32_t frame, uint32_t source_frame,
                                 double timestamp);

void addSkeletonCommand(CLI::App& app);

}  // namespace mugen::skeleton
