// The JSON summary every program writes with --report FILE: counts, timings, quality figures.
#pragma once

#include <chrono>
#include <nlohmann/json.hpp>
#include <string>

namespace mugen {

// Writes the report atomically; an empty path does nothing.
void writeReport(const std::string& path, const nlohmann::json& report);

// Seconds since construction, for the timings in a report.
class Stopwatch {
 public:
  Stopwatch() : start_(std::chrono::steady_clock::now()) {}
  double seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::chrono::steady_clock::time_point start_;
};

}  // namespace mugen
