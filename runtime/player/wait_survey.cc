#include "runtime/player/wait_survey.h"

#include <algorithm>
#include <random>

#include "core/error.h"

namespace mugen::runtime {

WaitSurvey surveyRequestWaits(const MotionGraph& graph, const PlayerOptions& player_options,
                              const WaitSurveyOptions& options) {
  MUGEN_CHECK(options.requests > 0, "--requests", "must be positive");
  MUGEN_CHECK(options.max_gap_s >= 0, "--max-gap", "must be >= 0 seconds");
  MUGEN_CHECK(graph.clips.size() >= 2, "graph", "a wait survey needs at least two clips");
  Player p(graph, player_options);
  std::mt19937_64 rng(options.seed);
  const double fps = graph.clips.front().fps;
  const auto max_gap = static_cast<uint64_t>(options.max_gap_s * fps);
  WaitSurvey s;
  const uint64_t step_limit = 1000000;  // a request never served within this: the player is broken
  for (int i = 0; i < options.requests; ++i) {
    const uint64_t gap = std::uniform_int_distribution<uint64_t>(0, max_gap)(rng);
    for (uint64_t k = 0; k < gap; ++k) p.advance();
    p.takeEvents();
    // The motion playing now (or being entered): the request asks for any other.
    const ContentFrame& f = p.current();
    const int now = f.transition >= 0 ? graph.transitions[f.transition].to_clip : f.clip;
    std::vector<int> others;
    for (int c = 0; c < static_cast<int>(graph.clips.size()); ++c)
      if (c != now) others.push_back(c);
    const int target = others[std::uniform_int_distribution<size_t>(0, others.size() - 1)(rng)];
    const int32_t predicted = p.request(target);
    if (predicted < 0) {
      ++s.unreachable;
      continue;
    }
    int32_t measured = -1;
    for (uint64_t k = 0; measured < 0; ++k) {
      MUGEN_CHECK(k < step_limit, "wait survey", "request " << i << " was never served");
      if (k > 0 || predicted > 0) p.advance();
      for (const PlayerEvent& e : p.takeEvents())
        if (e.kind == PlayerEvent::Kind::kRequestServed) measured = e.wait;
    }
    s.mismatches += measured != predicted;
    s.waits_s.push_back(measured / fps);
  }
  if (!s.waits_s.empty()) {
    std::vector<double> w = s.waits_s;
    std::sort(w.begin(), w.end());
    const size_t n = w.size();
    s.median_s = n % 2 ? w[n / 2] : 0.5 * (w[n / 2 - 1] + w[n / 2]);
    s.worst_s = w.back();
    double sum = 0;
    for (double x : w) sum += x;
    s.mean_s = sum / static_cast<double>(n);
  }
  return s;
}

nlohmann::json WaitSurvey::json() const {
  return {{"requests_served", waits_s.size()}, {"unreachable", unreachable},
          {"mismatches", mismatches},          {"median_s", median_s},
          {"mean_s", mean_s},                  {"worst_s", worst_s},
          {"waits_s", waits_s}};
}

}  // namespace mugen::runtime
