// How long a transition takes. A transition carries every skeleton point from the source pose to
// the aligned target pose; played in f in-between frames with the smoothstep timing of the
// transition clips (docs/transitions.md), its fastest step is 1.5 / (f + 1) of the way, so a
// point that travels D moves at most 1.5 D / (f + 1) per frame. The length is the fewest frames
// that keep that under `pop` times the clips' own fast speed (their 99th percentile of per-frame
// point speed), between a least and a most: near poses join quickly, far ones take their time.
#pragma once

#include <vector>

#include "preprocess/link/search.h"

namespace mugen::link {

struct PacingOptions {
  int min_frames = 4;
  int max_frames = 16;
  // The designed ratio of a transition's fastest point speed to the clips' 99th-percentile speed
  // (below the 1.5 that playback tolerates: the skeleton interpolation turns segments rather than
  // blending points, so points do not travel on straight lines at even pace).
  double pop = 1.0;
  double sample_rate = 4;  // Eq. 6's R for the point correspondence, as in linking
};

// Per-frame speed (metres per frame) of the skeleton points of each clip between consecutive
// frames with equal part counts (points paired by the part correspondence, as a transition pairs
// them), all clips together: its `quantile` (0..1). 0 when no consecutive frames pair up.
double clipPointSpeedQuantile(const std::vector<ClipSkeletons>& clips, double quantile, double sample_rate);

// The farthest any skeleton point travels from the source pose to the target pose aligned by
// (yaw, translation): p_source = R_z(yaw) p_target + translation. Negative when the skeletons
// cannot be paired (invalid or different part counts).
double poseTravel(const Skeleton& source, const Skeleton& target, double yaw,
                  const Eigen::Vector3d& translation, double sample_rate);

// In-between frames for a travel of `travel` metres at the reference speed (metres per frame).
int transitionFrames(double travel, double reference_speed, const PacingOptions& options);

}  // namespace mugen::link
