// How long a transition takes. A transition carries every skeleton point from the source pose to
// the aligned target pose; played in f in-between frames with the smoothstep timing of the
// transition clips (docs/transitions.md), its fastest step is 1.5 / (f + 1) of the way, so the
// skeleton, whose points travel D on average, moves about 1.5 D / (f + 1) in that frame. The
// length is the fewest frames that keep that under `pop` times the clips' own fast speed (the
// 99th percentile over their frames of the skeleton's per-frame speed), between a least and a
// most: near poses join quickly, far ones take their time. A frame's speed is measured as
// playback measures it: the mean distance from each point of one frame's skeleton to the nearest
// point of the next's, both ways.
#pragma once

#include <vector>

#include "preprocess/link/search.h"

namespace mugen::link {

struct PacingOptions {
  int min_frames = 8;
  int max_frames = 16;
  // The designed ratio of a transition's fastest point speed to the clips' 99th-percentile speed
  // (below the 1.5 that playback tolerates: the skeleton interpolation turns segments rather than
  // blending points, so points do not travel on straight lines at even pace).
  double pop = 1.0;
  double sample_rate = 4;  // Eq. 6's R for the point correspondence, as in linking
};

// The skeleton's per-frame speed (metres per frame: the mean nearest-point distance between
// consecutive frames' skeletons, both ways, at most 256 points each, evenly over the parts' points)
// over every step of every clip: its `quantile` (0..1). 0 when no clip has two valid frames.
double clipPointSpeedQuantile(const std::vector<ClipSkeletons>& clips, double quantile, double sample_rate);

// How far the skeleton points travel on average from the source pose to the target pose aligned
// by (yaw, translation), p_source = R_z(yaw) p_target + translation, points paired as the
// transition pairs them. Negative when the skeletons cannot be paired (invalid or different part
// counts).
double poseTravel(const Skeleton& source, const Skeleton& target, double yaw,
                  const Eigen::Vector3d& translation, double sample_rate);

// In-between frames for a travel of `travel` metres at the reference speed (metres per frame).
int transitionFrames(double travel, double reference_speed, const PacingOptions& options);

}  // namespace mugen::link
