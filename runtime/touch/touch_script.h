// A visitor's stylus, scripted: plays the graph as the runtime would (same config, same pacing
// of display frames, no rendering) and builds a Hydra report stream whose tip reaches each named
// body part of the displayed performer at its time, from a stand-off beside it, and draws back.
// Each touch changes what plays next, so the path is built one touch at a time, replaying the
// touches before it. The demo replays the result through `--input replay:FILE`.
#pragma once

#include <string>
#include <vector>

#include "runtime/input/input_config.h"
#include "runtime/input/replay.h"
#include "runtime/playback.h"
#include "runtime/touch/interaction.h"

namespace mugen::runtime::touch {

struct TouchTarget {
  std::string part;  // a body part name (docs/input.md, "Body parts")
  double at_s = 0;   // when the tip reaches it (the playback's clock)
};

struct TouchScript {
  input::Recording recording;
  std::vector<TouchRecord> touches;  // what replaying it touches, in order
};

// Throws mugen::Error when targets are out of order or too close in time, a part is not found
// on the displayed skeleton, or the replayed path does not touch the parts asked for.
TouchScript scriptTouches(const PlaybackOptions& playback, const input::InteractionConfig& interaction,
                          const std::vector<TouchTarget>& targets);

}  // namespace mugen::runtime::touch
