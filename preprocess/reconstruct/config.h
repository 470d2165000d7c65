// The reconstruction's settings: one JSON file (docs/reconstruction.md lists every field), with
// per-camera overrides for segmentation. Defaults suit the virtual studio; a real studio tunes
// the thresholds per camera.
#pragma once

#include <Eigen/Geometry>
#include <map>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <vector>

namespace mugen::reconstruct {

// One morphological step on a silhouette, with a disc of radius `px`.
struct MorphologyStep {
  enum class Op { kOpen, kClose, kDilate, kErode } op = Op::kOpen;
  int px = 1;
};

struct SegmentParams {
  // kBackground: compare with the camera's background plate (hue-aware, shadow tolerant).
  // kThreshold: foreground where the image is brighter than `threshold` (dark backdrop, no plate:
  // the Middlebury recipe).
  // kMask: the silhouettes the take brought with it (an import's mask=), thresholded at 128 and
  // used as they are. A camera whose take has masks uses them unless the config names a method.
  enum class Method { kBackground, kThreshold, kMask } method = Method::kBackground;
  bool method_given = false;  // the config named `method` (else a take's masks take precedence)

  // kBackground. A pixel I against plate B (RGB in 0..1) is foreground when its chroma differs:
  // the sine of the angle between I and B exceeds chroma_threshold (brightness-independent, so a
  // shadow, which scales B, does not count) - or when its brightness ratio
  // alpha = (I.B)/(B.B) leaves [shadow_min, highlight_max] (darker than any shadow, brighter than
  // any highlight). Differences smaller than noise_floor (Euclidean, 0..sqrt(3)) are background.
  // Dark pixels have no reliable chroma: the angle's denominator never falls below dark_floor.
  double chroma_threshold = 0.10;
  double shadow_min = 0.45;
  double highlight_max = 1.35;
  double noise_floor = 0.04;
  double dark_floor = 0.12;
  int blur_px = 1;  // box blur radius applied to image and plate first (0: none)

  // kThreshold: luma (Rec. 601) in 0..1 compared with `threshold`.
  double threshold = 0.19;

  std::vector<MorphologyStep> morphology = {{MorphologyStep::Op::kOpen, 1},
                                            {MorphologyStep::Op::kClose, 2}};
  // Foreground components below min_component_px pixels, or below min_component_fraction of the
  // largest component, are dropped. Background holes enclosed by foreground and at most
  // fill_holes_px pixels are filled (0: none).
  int min_component_px = 64;
  double min_component_fraction = 0.0;
  int fill_holes_px = 0;
};

struct CarveParams {
  double voxel_size = 0.005;                          // metres
  std::optional<Eigen::AlignedBox3d> capture_volume;  // overrides the rig's
  // A voxel is kept only where at least this many cameras see it (in front of the camera and
  // inside its image); regions fewer cameras see are not constrained enough to trust.
  int min_views = 2;
  int coarse_cell = 32;     // voxels per side of the top-level cells of the coarse-to-fine carve
  double margin_px = 1.0;   // widening of each cell's image footprint (lens distortion, rounding)
};

struct SurfaceParams {
  int closing_steps = 0;        // morphological closing of the hull before meshing (voxels)
  int levelset_smoothing = 0;   // OpenVDB level-set smoothing iterations
  double adaptivity = 0.0;      // volumeToMesh adaptivity (0: uniform quads)
  // Components with fewer triangles than this fraction of the largest one, or fewer than
  // min_component_triangles, are removed.
  double min_component_fraction = 0.05;
  int min_component_triangles = 0;
  // Taubin lambda|mu smoothing: alternating shrink and inflate steps that do not shrink the shape.
  int smoothing_iterations = 10;
  double smoothing_lambda = 0.5;
  double smoothing_mu = -0.53;
  // After meshing (and smoothing), move each vertex along its normal, by at most one voxel, onto
  // the boundary of the silhouette cones (surface.h, refineToSilhouettes).
  bool refine_to_silhouettes = true;
};

struct ColourParams {
  bool blend_two = true;         // blend the two most frontal cameras, weighted by their cosines
  double min_cos = 0.05;         // a camera must face the vertex at least this much
  double depth_tolerance = 2.0;  // visibility slack, in voxel sizes
  double depth_map_scale = 0.5;  // depth maps at this fraction of the image size
  // The second camera is blended in only when its cosine is at least this fraction of the best.
  double second_min_ratio = 0.7;
  // With silhouettes: a colour sample fewer than this many pixels inside the silhouette is
  // taken this far inside instead. A pixel at the outline mixes the performer with the
  // background behind (0 turns this off).
  double rim_px = 2.5;
};

// Silhouette-cue fusion (segment_fusion.h): off by default.
struct FusionParams {
  bool enabled = false;
  // A shadow-like pixel (plate chroma, brightness ratio at least shadow_min) darker than this
  // ratio of its plate is ambiguous: the plate in shadow, or a performer of the plate's hue.
  double ambiguous_alpha = 0.9;
  // Of the cameras that see a voxel, at least this share must see it as clear foreground (and
  // at least carve.min_views of them) for the others' ambiguous pixels to be overruled.
  double min_clear_fraction = 0.5;
  // Voxels lower than this above the floor (z = 0, metres) are never rescued: the performer's
  // shadow on the floor lies beside the feet, where half the cameras see a foot.
  double min_height = 0.3;
};

struct ReconstructConfig {
  enum class OnError { kFail, kSkip } on_error = OnError::kFail;
  SegmentParams segment;                                 // defaults for every camera
  std::map<std::string, SegmentParams> camera_segment;  // per-camera, complete after load
  CarveParams carve;
  SurfaceParams surface;
  ColourParams colour;
  FusionParams fusion;

  const SegmentParams& segmentFor(const std::string& camera) const;

  // Parses the JSON; unknown keys and wrong types are errors naming `where` and the field.
  static ReconstructConfig fromJson(const nlohmann::json& j, const std::string& where);
  static ReconstructConfig load(const std::string& path);
  nlohmann::json toJson() const;
};

}  // namespace mugen::reconstruct
