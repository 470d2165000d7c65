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
#include "runtime/touch/interaction.h"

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
  MUGEN_CHECK(a.display == "headless" || a.display == "window", "--display",
              "unknown display '" << a.display << "' (window, headless)");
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
  if (a.display == "headless") {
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
  ctx->makeCurrent();

  Playback playback(po);
  const uint64_t frames =
      a.frames ? a.frames : (a.display == "headless" ? static_cast<uint64_t>(po.config.display_hz * 10) : 0);
  std::unique_ptr<VideoWriter> video;
  if (!a.out.empty() && !a.no_video && haveFfmpeg())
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
    if (!a.out.empty()) {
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
  report["output_size"] = {playback.renderer()->outputWidth(), playback.renderer()->outputHeight()};
  writeReport(a.report, report);
  spdlog::info("played {} display frames, {} transitions, mean frame {:.1f} ms",
               report["display_frames"].get<uint64_t>(), report["transitions_taken"].get<uint64_t>(),
               report["frame_ms_mean"].get<double>());
  return 0;
}

}  // namespace

int programMain(int argc, char** argv) {
  CLI::App app{
      "mugen-runtime: plays a motion graph as an endless free-viewpoint performance, in stereo "
      "or headless, switching motion when a visitor touches the avatar."};
  Args a;
  app.add_option("graph_dir", a.graph_dir, "motion graph folder (graph.json + clips)");
  app.add_option("--config", a.config, "runtime config (JSON: display, screen, head, player)");
  app.add_option("--display", a.display, "window or headless (EGL, no X server)")
      ->check(CLI::IsMember({"window", "headless"}));
  app.add_option("--stereo", a.stereo, "mono, side-by-side, top-bottom, anaglyph, quad-buffer");
  app.add_option("--mode", a.mode, "loop, random or interactive (default: the config's)");
  app.add_option("--frames", a.frames, "display frames to play (0: until closed; headless: 10 s)");
  app.add_option("--out", a.out, "folder for frames/, performance.mp4 (ffmpeg) and events.jsonl");
  app.add_option("--png-every", a.png_every, "write every Nth frame as PNG into OUT/frames (0: none)");
  app.add_flag("--no-video", a.no_video, "do not encode OUT/performance.mp4");
  app.add_option("--input", a.input, "none, hid or replay:FILE");
  app.add_option("--report", a.report, "write a JSON summary here");
  input::addRecordInputCommand(app);
  CLI11_PARSE(app, argc, argv);
  if (app.get_subcommands().size() > 0) return 0;  // a subcommand ran in its callback
  return runMain("runtime", [&] {
    MUGEN_CHECK(!a.graph_dir.empty(), "mugen-runtime", "graph_dir is required (see --help)");
    return play(a);
  });
}

}  // namespace mugen::runtime
