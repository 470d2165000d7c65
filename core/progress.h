// Progress for long work: a bar with done/total and time left on a terminal, plain log lines
// (at most one every few seconds) otherwise. Thread-safe: tick() may be called from TBB tasks.
#pragma once

#include <atomic>
#include <chrono>
#include <mutex>
#include <string>

namespace mugen {

class Progress {
 public:
  Progress(std::string label, size_t total);
  ~Progress();  // finishes the line
  void tick(size_t n = 1);
  void finish();
  // A short status shown after the count ("2 running, 1 failed"); redraws when it changes.
  void setNote(std::string note);

 private:
  void draw(bool final_line);
  std::string label_;
  std::string note_;
  size_t total_;
  std::atomic<size_t> done_{0};
  std::chrono::steady_clock::time_point start_, last_draw_;
  std::mutex mutex_;
  bool tty_ = false;
  bool finished_ = false;
};

}  // namespace mugen
