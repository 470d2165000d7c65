#include "runtime/playback.h"

#include <filesystem>
#include <fstream>
#include <spdlog/spdlog.h>

#include "core/error.h"
#include "core/report.h"

namespace mugen::runtime {

size_t residentBytes() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::stoull(line.substr(6)) * 1024;
  return 0;
}

Playback::Playback(const PlaybackOptions& options) : options_(options) {
  const Stopwatch sw;
  const std::string graph_path = (std::filesystem::path(options.graph_dir) / "graph.json").string();
  MUGEN_CHECK(std::filesystem::exists(graph_path), options.graph_dir,
              "not a motion graph folder: graph.json is missing (run mugen-preprocess link)");
  graph_ = MotionGraph::load(graph_path);
  MUGEN_CHECK(!graph_.clips.empty(), graph_path, "the graph has no clips");
  fps_ = graph_.clips.front().fps;
  for (const GraphClip& c : graph_.clips)
    MUGEN_CHECK(std::abs(c.fps - fps_) < 1e-6, graph_path + ": clip " + c.name,
                "frame rate " << c.fps << " differs from the other clips' " << fps_);
  cache_ = std::make_unique<ClipCache>(options.graph_dir, graph_, options.config.cache_frames);

  PlayerOptions po;
  po.mode = parsePlayMode(options.mode.empty() ? options.config.mode : options.mode);
  po.start_clip = options.config.start_clip;
  if (!po.start_clip.empty() && graph_.clipIndex(po.start_clip) < 0) {
    // Linking may prune a clip that never joined the others: play what the graph has.
    spdlog::warn("{}: the graph has no clip '{}' to start with (pruned when linking?); starting "
                 "with '{}'", graph_path, po.start_clip, graph_.clips.front().name);
    po.start_clip.clear();
  }
  po.weights = options.config.weights;
  po.seed = options.config.seed;
  po.min_segment_s = options.config.min_segment_s;
  try {
    player_ = std::make_unique<Player>(graph_, po);
  } catch (const Error& e) {
    // Name the config file with the field it rejects (player.weights.NAME, ...).
    if (options.config.source.empty() || e.where().rfind("player.", 0) != 0) throw;
    throw Error(options.config.source + ": " + e.where(), e.why());
  }
  experience_ = std::make_unique<Experience>(graph_);
  clock_ = std::make_unique<ContentClock>(fps_, options.config.display_hz);
  log_ = options.event_log_path.empty() ? std::make_unique<EventLog>()
                                        : std::make_unique<EventLog>(options.event_log_path);
  clip_frames_shown_.assign(graph_.clips.size(), 0);

  if (options.render) {
    RenderSettings rs;
    rs.eye_width = options.config.eye_width;
    rs.eye_height = options.config.eye_height;
    rs.mode = options.stereo;
    rs.screen = options.config.screen;
    rs.near_m = options.config.near_m;
    rs.far_m = options.config.far_m;
    rs.relight = options.config.relight;
    renderer_ = std::make_unique<Renderer>(rs);
  }
  a_ = player_->current();
  b_ = player_->advance();
  frame_a_ = fetch(a_);
  frame_b_ = fetch(b_);
  experience_->add(a_, &frame_a_->skeleton);
  startup_s_ = sw.seconds();
  log_->write(0, "start", {{"graph", options.graph_dir},
                           {"mode", playModeName(po.mode)},
                           {"stereo", stereoModeName(options.stereo)},
                           {"startup_s", startup_s_}});
}

Playback::~Playback() = default;

std::shared_ptr<const ClipFrame> Playback::fetch(ContentFrame& f) {
  // A frame that fails to stream takes its clip out of the graph; the player moves elsewhere
  // and we try again (bounded by the number of clips).
  for (size_t attempt = 0; attempt <= graph_.clips.size(); ++attempt) {
    try {
      if (f.transition >= 0) return cache_->transitionFrame(f.transition, f.frame);
      return cache_->clipFrame(f.clip, f.frame);
    } catch (const Error& e) {
      const int bad = f.transition >= 0 ? graph_.transitions[f.transition].to_clip : f.clip;
      spdlog::error("streaming failed, taking clip '{}' out of the graph: {}",
                    graph_.clips[bad].name, e.what());
      log_->write(display_.content_time_s, "clip_failed",
                  {{"clip", graph_.clips[bad].name}, {"error", e.what()}});
      ++clips_removed_;
      player_->removeClip(bad);
      f = player_->current();
    }
  }
  throw Error(options_.graph_dir, "every clip failed to stream");
}

int32_t Playback::requestMotion(const std::string& clip, const std::string& why) {
  const int c = graph_.clipIndex(clip);
  MUGEN_CHECK(c >= 0, "request", "the graph has no motion '" << clip << "'");
  ++requests_;
  const int32_t wait = player_->request(c);
  log_->write(display_.content_time_s, "request",
              {{"clip", clip}, {"source", why}, {"predicted_wait_frames", wait}});
  return wait;
}

void Playback::advanceContent() {
  a_ = b_;
  frame_a_ = frame_b_;
  experience_->add(a_, &frame_a_->skeleton);
  b_ = player_->advance();
  for (const PlayerEvent& e : player_->takeEvents()) {
    const double t = display_.content_time_s;
    switch (e.kind) {
      case PlayerEvent::Kind::kTransition: {
        ++transitions_taken_;
        const Transition& tr = graph_.transitions[e.transition];
        log_->write(t, "transition",
                    {{"from", graph_.clips[tr.from_clip].name}, {"from_frame", tr.from_frame},
                     {"to", graph_.clips[tr.to_clip].name}, {"to_frame", tr.to_frame},
                     {"index", e.transition}});
        break;
      }
      case PlayerEvent::Kind::kRequestServed:
        log_->write(t, "request_served",
                    {{"clip", graph_.clips[e.clip].name}, {"wait_frames", e.wait}});
        break;
      case PlayerEvent::Kind::kClipRemoved:
        log_->write(t, "clip_removed", {{"clip", graph_.clips[e.clip].name}});
        break;
      case PlayerEvent::Kind::kRequest:
        break;
    }
  }
  frame_b_ = fetch(b_);
}

const DisplayFrame& Playback::step() {
  const Stopwatch sw;
  const ContentClock::Tick tick = clock_->tick();
  for (uint32_t i = 0; i < tick.advance; ++i) advanceContent();
  display_.content_time_s = static_cast<double>(tick.content_index) / fps_;
  while (script_next_ < options_.config.script.size() &&
         options_.config.script[script_next_].at_s <= display_.content_time_s) {
    const std::string& clip = options_.config.script[script_next_].clip;
    if (graph_.clipIndex(clip) >= 0) {
      requestMotion(clip, "script");
    } else {
      spdlog::warn("script: the graph has no motion '{}'; request skipped", clip);
      log_->write(display_.content_time_s, "request_skipped", {{"clip", clip}, {"source", "script"}});
    }
    ++script_next_;
  }
  display_.index = clock_->displayFrames() - 1;
  display_.shown = a_;
  display_.next = b_;
  display_.alpha = tick.alpha;
  if (a_.clip >= 0) ++clip_frames_shown_[a_.clip];
  if (renderer_) {
    AvatarDraw da{&frame_a_->mesh, a_.world_from_content};
    AvatarDraw db{&frame_b_->mesh, b_.world_from_content};
    renderer_->render(da, &db, tick.alpha, options_.config.head, options_.config.eye_separation);
  }
  display_.render_ms = sw.seconds() * 1000;
  render_ms_total_ += display_.render_ms;
  render_ms_max_ = std::max(render_ms_max_, display_.render_ms);
  return display_;
}

Image Playback::readImage() const {
  MUGEN_CHECK(renderer_ != nullptr, "playback", "rendering is off");
  return renderer_->readOutput();
}

nlohmann::json Playback::report() const {
  nlohmann::json clips = nlohmann::json::object();
  for (size_t c = 0; c < graph_.clips.size(); ++c) clips[graph_.clips[c].name] = clip_frames_shown_[c];
  const double n = static_cast<double>(std::max<uint64_t>(1, clock_->displayFrames()));
  return {{"graph", options_.graph_dir},
          {"clips", graph_.clips.size()},
          {"transitions", graph_.transitions.size()},
          {"startup_s", startup_s_},
          {"display_frames", clock_->displayFrames()},
          {"content_steps", player_->step()},
          {"transitions_taken", transitions_taken_},
          {"requests", requests_},
          {"clips_removed", clips_removed_},
          {"frames_shown_per_clip", clips},
          {"frame_ms_mean", render_ms_total_ / n},
          {"frame_ms_max", render_ms_max_},
          {"cache", {{"capacity_frames", cache_->capacity()},
                     {"frames", cache_->size()},
                     {"bytes", cache_->bytesCached()},
                     {"hits", cache_->hits()},
                     {"misses", cache_->misses()}}},
          {"resident_bytes", residentBytes()},
          {"experience", experience_->report()}};
}

}  // namespace mugen::runtime
