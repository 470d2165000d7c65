#include "runtime/program.h"

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <spdlog/spdlog.h>

#include "core/cli.h"
#include "core/error.h"
#include "core/gl/context.h"
#include "core/progress.h"
#include "core/report.h"
#include "runtime/playback.h"
#include "runtime/input/hid_source.h"
#include "runtime/input/record_command.h"
#include "runtime/input/replay.h"
#include "runtime/player/wait_survey.h"
#include "runtime/touch/interaction.h"
#include "runtime/touch/touch_script.h"

namespace mugen::runtime {

namespace {

struct Args {
  std::string graph_dir;
  std::string config;
  std::string display = "headless";
  std::string stereo = "side-by-side";
  std::string mode;
  uint64_t frames = 0;
  std::string out;
  std::string input = "none";
  std::string report;
  bool no_video = false;
  int png_every = 1;
};

bool haveFfmpeg() { return std::system("command -v ffmpeg >/dev/null 2>&1") == 0; }

// Pipes raw RGB frames into ffmpeg for an H.264 mp4; the file appears under its final name only
// when ffmpeg finished cleanly.
class VideoWriter {
 public:
  VideoWriter(const std::string& path, int w, int h, double fps) : path_(path) {
    tmp_ = path + ".tmp.mp4";
    const std::string cmd = "ffmpeg -loglevel error -y -f rawvideo -pix_fmt rgb24 -s " +
                            std::to_string(w) + "x" + std::to_string(h) + " -r " +
                            std::to_string(fps) +
                            " -i - -c:v libx264 -preset veryfast -crf 20 -pix_fmt yuv420p '" +
                            tmp_ + "'";
    pipe_ = ::popen(cmd.c_str(), "w");
    if (!pipe_) throw Error(path, "cannot start ffmpeg");
  }
  ~VideoWriter() {
    if (pipe_) ::pclose(pipe_);
    std::remove(tmp_.c_str());
  }
  void write(const Image& img) {
    if (std::fwrite(img.data.data(), 1, img.data.size(), pipe_) != img.data.size())
      throw Error(path_, "ffmpeg stopped taking frames");
  }
  void finish() {
    const int rc = ::pclose(pipe_);
    pipe_ = nullptr;
    if (rc != 0) throw Error(path_, "ffmpeg failed (exit status " + std::to_string(rc) + ")");
    std::filesystem::rename(tmp_, path_);
  }

 private:
  std::string path_, tmp_;
  FILE* pipe_ = nullptr;
};

void writePng(const std::string& path, const Image& img) {
  cv::Mat rgb(img.height, img.width, CV_8UC3, const_cast<uint8_t*>(img.data.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  const std::string tmp = path + ".tmp.png";
  if (!cv::imwrite(tmp, bgr)) throw Error(path, "cannot write the PNG frame");
  std::filesystem::rename(tmp, path);
}

int play(const Args& a) {
  PlaybackOptions po;
  po.graph_dir = a.graph_dir;
  po.config = a.config.empty() ? RuntimeConfig::defaults() : RuntimeConfig::load(a.config);
  po.stereo = parseStereoMode(a.stereo);
  po.mode = a.mode;
  MUGEN_CHECK(a.display == "headless" || a.display == "window" || a.display == "none", "--display",
              "unknown display '" << a.display << "' (window, headless, none)");
  po.render = a.display != "none";
  // Touch input: the config's "input" and "touch" sections (docs/input.md).
  std::unique_ptr<touch::Interaction> interaction;
  if (a.input != "none") {
    const input::InteractionConfig ic =
        a.config.empty() ? input::InteractionConfig{} : input::loadInteractionConfig(a.config);
    std::unique_ptr<input::ReportSource> source;
    if (a.input == "hid") {
      source = std::make_unique<input::HidSource>(ic.input);
    } else if (a.input.rfind("replay:", 0) == 0) {
      input::Recording rec = input::readRecording(a.input.substr(7));
      MUGEN_CHECK(rec.device == ic.input.device, a.input,
                  "the recording is of a " << input::deviceKindName(rec.device) << " but the config's input device is "
                                           << input::deviceKindName(ic.input.device));
      source = std::make_unique<input::ReplaySource>(std::move(rec));
    } else {
      throw Error("--input", "unknown input '" + a.input + "' (none, hid, replay:FILE)");
    }
    interaction = std::make_unique<touch::Interaction>(ic, std::move(source));
  }
  if (po.stereo == StereoMode::kQuadBuffer && a.display == "headless")
    throw Error("--stereo quad-buffer",
                "quad-buffer stereo needs a window on a display whose GL offers a stereo visual "
                "(GL_STEREO); headless rendering has no left/right back buffers: use "
                "side-by-side, top-bottom or anaglyph");
  if (!a.out.empty()) {
    std::filesystem::create_directories(std::filesystem::path(a.out) / "frames");
    po.event_log_path = (std::filesystem::path(a.out) / "events.jsonl").string();
  }

  std::unique_ptr<gl::Context> ctx;
  gl::WindowContext* window = nullptr;
  if (a.display == "none") {
    // Player and streaming only: for long surveys of what would be shown.
  } else if (a.display == "headless") {
    ctx = std::make_unique<gl::EglOffscreenContext>();
  } else {
    gl::WindowOptions wo;
    wo.width = po.config.eye_width * (po.stereo == StereoMode::kSideBySide ? 2 : 1);
    wo.height = po.config.eye_height * (po.stereo == StereoMode::kTopBottom ? 2 : 1);
    wo.title = "mugen";
    auto w = std::make_unique<gl::WindowContext>(wo);
    window = w.get();
    ctx = std::move(w);
  }
  if (ctx) ctx->makeCurrent();

  Playback playback(po);
  const uint64_t frames =
      a.frames ? a.frames : (a.display != "window" ? static_cast<uint64_t>(po.config.display_hz * 10) : 0);
  std::unique_ptr<VideoWriter> video;
  if (!a.out.empty() && po.render && !a.no_video && haveFfmpeg())
    video = std::make_unique<VideoWriter>((std::filesystem::path(a.out) / "performance.mp4").string(),
                                          playback.renderer()->outputWidth(),
                                          playback.renderer()->outputHeight(), po.config.display_hz);
  std::unique_ptr<Progress> progress;
  if (frames) progress = std::make_unique<Progress>("playing", frames);
  const auto wall_start = std::chrono::steady_clock::now();
  for (uint64_t i = 0; frames == 0 || i < frames; ++i) {
    if (interaction) {
      // Headless runs are paced by display frames (replays then land on the same frames every
      // run); a window by the wall clock, as a live device is.
      const double now = window ? std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count()
                                : static_cast<double>(i) / po.config.display_hz;
      interaction->update(playback, now);
    }
    const DisplayFrame& d = playback.step();
    if (interaction) interaction->afterStep(d);
    if (window) {
      int w = 0, h = 0;
      window->framebufferSize(&w, &h);
      playback.renderer()->presentTo(w, h);
      window->swapBuffers();
      window->pollEvents();
      if (window->shouldClose()) break;
    }
    if (!a.out.empty() && po.render) {
      const Image img = playback.readImage();
      if (video) video->write(img);
      if (a.png_every > 0 && d.index % static_cast<uint64_t>(a.png_every) == 0) {
        char name[64];
        std::snprintf(name, sizeof name, "frame_%06llu.png", static_cast<unsigned long long>(d.index));
        writePng((std::filesystem::path(a.out) / "frames" / name).string(), img);
      }
    }
    if (progress) progress->tick();
  }
  if (progress) progress->finish();
  if (video) video->finish();
  nlohmann::json report = playback.report();
  report["display"] = a.display;
  report["stereo"] = a.stereo;
  if (interaction) report["input"] = interaction->report();
  if (po.render)
    report["output_size"] = {playback.renderer()->outputWidth(), playback.renderer()->outputHeight()};
  writeReport(a.report, report);
  spdlog::info("played {} display frames, {} transitions, mean frame {:.1f} ms",
               report["display_frames"].get<uint64_t>(), report["transitions_taken"].get<uint64_t>(),
               report["frame_ms_mean"].get<double>());
  return 0;
}

// `wait-survey`: requests at random moments, timed until the requested motion plays.
void addWaitSurveyCommand(CLI::App& app) {
  struct SurveyArgs {
    std::string graph_dir, config, mode = "interactive", report;
    WaitSurveyOptions survey;
  };
  auto a = std::make_shared<SurveyArgs>();
  CLI::App* c = app.add_subcommand(
      "wait-survey", "request other motions at seeded random moments and time each until it plays");
  c->add_option("graph_dir", a->graph_dir, "motion graph folder")->required();
  c->add_option("--config", a->config, "runtime config (its player section)");
  c->add_option("--mode", a->mode, "loop, random or interactive")->capture_default_str();
  c->add_option("--requests", a->survey.requests, "how many requests")->capture_default_str();
  c->add_option("--seed", a->survey.seed, "seed of the moments and targets")->capture_default_str();
  c->add_option("--max-gap", a->survey.max_gap_s, "seconds of playback between requests, at most")
      ->capture_default_str();
  c->add_option("--report", a->report, "write a JSON summary here");
  c->callback([a] {
    const int rc = runMain("runtime", [a] {
      const RuntimeConfig cfg = a->config.empty() ? RuntimeConfig::defaults() : RuntimeConfig::load(a->config);
      const MotionGraph g = MotionGraph::load((std::filesystem::path(a->graph_dir) / "graph.json").string());
      PlayerOptions po;
      po.mode = parsePlayMode(a->mode);
      po.start_clip = g.clipIndex(cfg.start_clip) >= 0 ? cfg.start_clip : "";
      po.weights = cfg.weights;
      po.seed = cfg.seed;
      po.min_segment_s = cfg.min_segment_s;
      const WaitSurvey s = surveyRequestWaits(g, po, a->survey);
      std::printf("%zu requests served (%zu unreachable): wait median %.3f s, mean %.3f s, worst %.3f s; "
                  "%zu differ from the graph's prediction\n",
                  s.waits_s.size(), s.unreachable, s.median_s, s.mean_s, s.worst_s, s.mismatches);
      nlohmann::json r = s.json();
      r["graph"] = a->graph_dir;
      r["mode"] = a->mode;
      writeReport(a->report, r);
      return s.mismatches == 0 ? 0 : 1;
    });
    if (rc != 0) throw CLI::RuntimeError(rc);
  });
}

// `touch-script`: a Hydra recording whose tip touches the named parts at the given times.
void addTouchScriptCommand(CLI::App& app) {
  struct ScriptArgs {
    std::string graph_dir, config, out, report;
    std::vector<std::string> touches;
  };
  auto a = std::make_shared<ScriptArgs>();
  CLI::App* c = app.add_subcommand(
      "touch-script", "write a stylus recording that touches the performer's parts at given times");
  c->add_option("graph_dir", a->graph_dir, "motion graph folder")->required();
  c->add_option("--config", a->config, "runtime config with player, input and touch sections")->required();
  c->add_option("--touch", a->touches, "PART@SECONDS, e.g. right_arm@5 (repeat, in order)")->required();
  c->add_option("--out", a->out, "recording to write (docs/input.md)")->required();
  c->add_option("--report", a->report, "write a JSON summary here");
  c->callback([a] {
    const int rc = runMain("runtime", [a] {
      std::vector<touch::TouchTarget> targets;
      for (const std::string& t : a->touches) {
        const size_t at = t.find('@');
        MUGEN_CHECK(at != std::string::npos && at > 0, "--touch " + t, "expected PART@SECONDS");
        try {
          targets.push_back({t.substr(0, at), std::stod(t.substr(at + 1))});
        } catch (const std::exception&) {
          throw Error("--touch " + t, "the time after '@' is not a number of seconds");
        }
      }
      PlaybackOptions po;
      po.graph_dir = a->graph_dir;
      po.config = RuntimeConfig::load(a->config);
      const touch::TouchScript s = touch::scriptTouches(po, input::loadInteractionConfig(a->config), targets);
      input::writeRecording(a->out, s.recording);
      nlohmann::json touched = nlohmann::json::array();
      for (const touch::TouchRecord& r : s.touches) {
        touched.push_back({{"t_s", r.t_s}, {"part", r.part}, {"clip", r.clip}});
        spdlog::info("the path touches {} at {:.2f} s{}", r.part, r.t_s, r.clip.empty() ? "" : " -> " + r.clip);
      }
      writeReport(a->report, {{"out", a->out}, {"reports", s.recording.reports.size()}, {"touches", touched}});
      return 0;
    });
    if (rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace

int programMain(int argc, char** argv) {
  CLI::App app{
      "mugen-runtime: plays a motion graph as an endless free-viewpoint performance, in stereo "
      "or headless, switching motion when a visitor touches the avatar."};
  Args a;
  app.add_option("graph_dir", a.graph_dir, "motion graph folder (graph.json + clips)");
  app.add_option("--config", a.config, "runtime config (JSON: display, screen, head, player)");
  app.add_option("--display", a.display, "window, headless (EGL, no X server) or none (no rendering)")
      ->check(CLI::IsMember({"window", "headless", "none"}));
  app.add_option("--stereo", a.stereo, "mono, side-by-side, top-bottom, anaglyph, quad-buffer");
  app.add_option("--mode", a.mode, "loop, random or interactive (default: the config's)");
  app.add_option("--frames", a.frames, "display frames to play (0: until closed; headless: 10 s)");
  app.add_option("--out", a.out, "folder for frames/, performance.mp4 (ffmpeg) and events.jsonl");
  app.add_option("--png-every", a.png_every, "write every Nth frame as PNG into OUT/frames (0: none)");
  app.add_flag("--no-video", a.no_video, "do not encode OUT/performance.mp4");
  app.add_option("--input", a.input, "none, hid or replay:FILE");
  app.add_option("--report", a.report, "write a JSON summary here");
  input::addRecordInputCommand(app);
  addWaitSurveyCommand(app);
  addTouchScriptCommand(app);
  CLI11_PARSE(app, argc, argv);
  if (app.get_subcommands().size() > 0) return 0;  // a subcommand ran in its callback
  return runMain("runtime", [&] {
    MUGEN_CHECK(!a.graph_dir.empty(), "mugen-runtime", "graph_dir is required (see --help)");
    return play(a);
  });
}

}  // namespace mugen::runtime
