// How fast the graph answers a visitor: requests for another motion at seeded random moments of
// a performance, each timed from the request until the requested motion plays, and checked
// against the wait the graph predicts.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <vector>

#include "core/graph.h"
#include "runtime/player/player.h"

namespace mugen::runtime {

struct WaitSurveyOptions {
  int requests = 100;
  uint64_t seed = 1;        // moments and targets (the player has its own seed)
  double max_gap_s = 8.0;   // the next request comes 0..max_gap_s after the previous is served
};

struct WaitSurvey {
  std::vector<double> waits_s;      // measured, one per served request
  size_t mismatches = 0;            // measured wait != predicted
  size_t unreachable = 0;           // requests the graph could not serve (skipped)
  double median_s = 0, worst_s = 0, mean_s = 0;
  nlohmann::json json() const;
};

// Throws mugen::Error for a graph whose clips cannot be reached at all.
WaitSurvey surveyRequestWaits(const MotionGraph& graph, const PlayerOptions& player,
                              const WaitSurveyOptions& options);

}  // namespace mugen::runtime
