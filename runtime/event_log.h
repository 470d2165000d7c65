// The runtime's event log: one JSON object per line (transitions taken, requests, touches,
// frame times), flushed as it goes so that a crash loses at most the last line.
#pragma once

#include <cstdio>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>

namespace mugen::runtime {

class EventLog {
 public:
  EventLog() = default;                   // discards everything
  explicit EventLog(const std::string& path);  // throws mugen::Error
  ~EventLog();
  EventLog(const EventLog&) = delete;
  EventLog& operator=(const EventLog&) = delete;

  // Writes {"t": seconds, "event": type, ...fields}.
  void write(double t_seconds, const std::string& type, nlohmann::json fields = {});
  size_t count() const { return count_; }

 private:
  std::FILE* f_ = nullptr;
  std::mutex mutex_;
  size_t count_ = 0;
};

}  // namespace mugen::runtime
