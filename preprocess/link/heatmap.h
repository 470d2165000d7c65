// Pictures of the transition search for people to look at: one PNG per ordered clip pair.
#pragma once

#include <cstdint>
#include <vector>

#include "preprocess/link/search.h"

namespace mugen::link {

// The window cost matrix of one clip pair as a PNG: source frames down, target frames across,
// colour (viridis) from 0 to twice the threshold, darkened above the threshold (where the value
// may be only the lower bound that decided it), black where no window matches, dark grey where a
// clip joined to itself is too near its own diagonal. The transitions are red rings; a green bar
// at the left marks the source's transitionable frames.
std::vector<uint8_t> renderHeatmapPng(const PairResult& pair,
                                      const std::vector<TransitionCandidate>& transitions,
                                      double threshold);

}  // namespace mugen::link
