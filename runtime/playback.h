// One performance: the graph, its clips streamed through a bounded cache, the player, the clock
// that maps display frames to content frames, the event log and the renderer. The program's
// headless and windowed loops and the tests all drive it one display frame at a time.
#pragma once

#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "core/graph.h"
#include "core/image.h"
#include "runtime/event_log.h"
#include "runtime/player/content_clock.h"
#include "runtime/player/experience.h"
#include "runtime/player/player.h"
#include "runtime/render/renderer.h"
#include "runtime/runtime_config.h"
#include "runtime/stream/clip_cache.h"

namespace mugen::runtime {

struct PlaybackOptions {
  std::string graph_dir;
  RuntimeConfig config = RuntimeConfig::defaults();
  StereoMode stereo = StereoMode::kSideBySide;
  std::string mode;  // overrides config.mode when non-empty
  std::string event_log_path;  // empty: no log file
  bool render = true;          // false: player and streaming only (no GL)
};

// What one display frame showed.
struct DisplayFrame {
  uint64_t index = 0;
  ContentFrame shown;   // the content frame blended from (A)
  ContentFrame next;    // the content frame blended toward (B)
  double alpha = 0;
  double content_time_s = 0;
  double render_ms = 0;
};

class Playback {
 public:
  explicit Playback(const PlaybackOptions& options);  // needs a current GL context when rendering
  ~Playback();

  // Advances one display frame: content steps, scripted requests, streaming, rendering.
  const DisplayFrame& step();
  Image readImage() const;  // the frame just rendered
  Renderer* renderer() { return renderer_.get(); }

  // Requests a switch to the named motion (touch, control API, script). Returns the predicted
  // wait in content frames, -1 when the graph cannot get there.
  int32_t requestMotion(const std::string& clip, const std::string& why);

  Player& player() { return *player_; }
  const MotionGraph& graph() const { return graph_; }
  EventLog& log() { return *log_; }
  // The mesh and skeleton currently displayed (frame A), e.g. for touch queries.
  std::shared_ptr<const ClipFrame> currentFrame() const { return frame_a_; }
  nlohmann::json report() const;
  double startupSeconds() const { return startup_s_; }

 private:
  void advanceContent();
  std::shared_ptr<const ClipFrame> fetch(ContentFrame& f);

  PlaybackOptions options_;
  MotionGraph graph_;
  std::unique_ptr<ClipCache> cache_;
  std::unique_ptr<Player> player_;
  std::unique_ptr<ContentClock> clock_;
  std::unique_ptr<EventLog> log_;
  std::unique_ptr<Renderer> renderer_;
  ContentFrame a_, b_;  // displayed content frame and the next one
  std::shared_ptr<const ClipFrame> frame_a_, frame_b_;
  DisplayFrame display_;
  size_t script_next_ = 0;
  double startup_s_ = 0;
  double fps_ = 30;
  std::unique_ptr<Experience> experience_;
  // Statistics for the report.
  std::vector<uint64_t> clip_frames_shown_;
  uint64_t transitions_taken_ = 0, clips_removed_ = 0, requests_ = 0;
  double render_ms_total_ = 0, render_ms_max_ = 0;
};

// Resident memory of this process in bytes (from /proc/self/status), 0 when unknown.
size_t residentBytes();

}  // namespace mugen::runtime
