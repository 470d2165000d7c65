#include "core/progress.h"

#include <unistd.h>

#include <cstdio>
#include <spdlog/spdlog.h>

namespace mugen {

Progress::Progress(std::string label, size_t total)
    : label_(std::move(label)), total_(total), start_(std::chrono::steady_clock::now()) {
  last_draw_ = start_;
  tty_ = ::isatty(::fileno(stderr)) != 0;
}

Progress::~Progress() { finish(); }

void Progress::tick(size_t n) {
  done_ += n;
  const auto now = std::chrono::steady_clock::now();
  std::unique_lock lock(mutex_, std::try_to_lock);
  if (!lock.owns_lock() || finished_) return;
  // Logs (not a terminal) get the final line from finish() alone, not twice.
  if (!tty_ && done_ >= total_) return;
  const auto interval = tty_ ? std::chrono::milliseconds(100) : std::chrono::milliseconds(5000);
  if (now - last_draw_ < interval && done_ < total_) return;
  last_draw_ = now;
  draw(false);
}

void Progress::setNote(std::string note) {
  std::lock_guard lock(mutex_);
  if (note == note_ || finished_) return;
  note_ = std::move(note);
  if (!tty_ && done_ >= total_) return;  // the final line from finish() says it
  last_draw_ = std::chrono::steady_clock::now();
  draw(false);
}

void Progress::finish() {
  std::lock_guard lock(mutex_);
  if (finished_) return;
  finished_ = true;
  draw(true);
}

void Progress::draw(bool final_line) {
  const size_t done = done_;
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double left = done > 0 && total_ > done ? elapsed / done * (total_ - done) : 0;
  if (tty_) {
    const int width = 30;
    const int filled = total_ ? static_cast<int>(width * done / total_) : width;
    std::string bar(filled, '#');
    bar.resize(width, '.');
    const std::string note = note_.empty() ? "" : ", " + note_;
    std::fprintf(stderr, "\r%s [%s] %zu/%zu%s  %.0fs elapsed, %.0fs left\033[K%s", label_.c_str(),
                 bar.c_str(), done, total_, note.c_str(), elapsed, left, final_line ? "\n" : "");
    std::fflush(stderr);
  } else {
    spdlog::info("{}: {}/{} done{}, {:.0f}s elapsed, {:.0f}s left", label_, done, total_,
                 note_.empty() ? "" : ", " + note_, elapsed, left);
  }
}

}  // namespace mugen
