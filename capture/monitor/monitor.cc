#include "capture/monitor/monitor.h"

#include <signal.h>
#include <time.h>
#include <spdlog/spdlog.h>
#include <tbb/parallel_for.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <thread>

#include "capture/daemon/protocol.h"
#include "capture/monitor/feed.h"
#include "capture/monitor/hull.h"
#include "capture/monitor/render.h"
#include "capture/monitor/window.h"
#include "core/cli.h"
#include "core/error.h"
#include "core/progress.h"
#include "core/report.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace mugen::capture::monitor {

namespace {

std::atomic<bool> g_stop{false};
void onSignal(int) { g_stop = true; }

double cpuS() {
  timespec ts{};
  ::clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

double nowS() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// The daemon's answer to {"cmd": "monitor"} and the rig in the feed's camera order.
struct Attachment {
  std::string feed;
  Rig rig;
  double fps = 30;
};

Attachment attach(const MonitorOptions& o) {
  const json r = daemon::request(o.socket, {{"cmd", "monitor"}}, 10);
  MUGEN_CHECK(r.value("ok", false), o.socket, r.value("error", std::string("the daemon refused the monitor")));
  Attachment a;
  a.feed = r.value("feed", std::string());
  a.fps = r.value("fps", 30.0);
  MUGEN_CHECK(!a.feed.empty(), o.socket, "the daemon has no monitor feed");
  const std::string rig_path = !o.rig.empty() ? o.rig : r.value("rig", std::string());
  MUGEN_CHECK(!rig_path.empty(), o.socket, "the daemon's studio has no rig; pass --rig RIG.json");
  a.rig = Rig::load(rig_path);
  MUGEN_CHECK(a.rig.capture_volume, rig_path, "has no capture_volume: the monitor carves inside it");
  return a;
}

// The rig's cameras in the feed's order, each checked against the size the daemon delivers.
Rig rigInFeedOrder(const Rig& rig, const FeedReader& feed) {
  Rig out = rig;
  out.cameras.clear();
  for (size_t i = 0; i < feed.cameraCount(); ++i) {
    const FeedCamera c = feed.camera(i);
    const Camera* cam = rig.find(c.name);
    MUGEN_CHECK(cam, "rig " + rig.name, "has no camera \"" << c.name << "\" (the daemon's camera " << i << ")");
    MUGEN_CHECK(cam->width == c.width && cam->height == c.height, "camera " + c.name,
                "the daemon delivers " << c.width << "x" << c.height << ", the rig says " << cam->width << "x"
                                       << cam->height);
    out.cameras.push_back(*cam);
  }
  return out;
}

class Monitor {
 public:
  explicit Monitor(const MonitorOptions& o)
      : o_(o), att_(attach(o)), feed_(att_.feed), rig_(rigInFeedOrder(att_.rig, feed_)) {
    std::vector<int> scales;
    for (size_t i = 0; i < rig_.cameras.size(); ++i) {
      CameraView v;
      v.name = rig_.cameras[i].name;
      v.scale = maskScaleFor(rig_.cameras[i].width, o.tile_width);
      scales.push_back(v.scale);
      views_.push_back(std::move(v));
    }
    counts_.assign(views_.size(), 0);
    plate_versions_.assign(views_.size(), 0);
    status_warnings_.resize(views_.size());
    Stopwatch sw;
    hull_ = std::make_unique<CoarseHull>(rig_, *rig_.capture_volume, o.voxel_m, scales);
    spdlog::info("monitor: {} cameras, hull grid {}x{}x{} at {} m (tables in {:.2f} s)", views_.size(), hull_->nx(),
                 hull_->ny(), hull_->nz(), o.voxel_m, sw.seconds());
  }

  int run();

 private:
  bool readFrames();
  void refreshPlatesAndStatus(double now);
  void update(double elapsed);
  void output(const Image& hull_panel, const std::string& caption, bool last);
  json report(double elapsed) const;

  MonitorOptions o_;
  Attachment att_;
  FeedReader feed_;
  Rig rig_;
  std::unique_ptr<CoarseHull> hull_;
  std::vector<CameraView> views_;
  std::vector<FeedFrame> fresh_;
  struct Reduced {
    int width = 0, height = 0;
    uint64_t count = 0;
    std::vector<uint8_t> rgb;
  };
  std::vector<Reduced> reduced_;  // frames reduced in place in the feed
  std::vector<char> has_fresh_;
  std::vector<uint64_t> counts_, plate_versions_;
  std::vector<std::vector<std::string>> status_warnings_;
  std::unique_ptr<MonitorWindow> window_;
  HullResult last_hull_;
  Image last_view_, last_panel_;
  json last_status_;
  uint64_t updates_ = 0, pngs_ = 0, status_failures_ = 0;
  double read_s_ = 0, views_s_ = 0, carve_s_ = 0, render_s_ = 0, write_s_ = 0;
  double last_status_poll_ = -1e9;
  double cpu_start_ = 0;
};

bool Monitor::readFrames() {
  fresh_.resize(views_.size());  // buffers kept from update to update
  reduced_.resize(views_.size());
  has_fresh_.assign(views_.size(), 0);
  // Cameras in parallel: on a loaded host the monitor's threads each get their share of the
  // processors, where one thread got one share; each camera's work is its own.
  tbb::parallel_for(size_t{0}, views_.size(), [&](size_t i) {
    CameraView& v = views_[i];
    // Exposure and focus change slowly: the whole frame is copied out for them on every tenth
    // frame the monitor takes; otherwise it is reduced in place in the feed.
    if (v.frames_seen % 10 == 0) {
      if (!feed_.latest(i, counts_[i], &fresh_[i])) return;
      counts_[i] = fresh_[i].frame_count;
      has_fresh_[i] = 2;
    } else {
      Reduced& r = reduced_[i];
      const bool whole = feed_.useLatest(i, counts_[i], [&](const uint8_t* d, int w, int h, PixelFormat f, uint64_t n) {
        reduceToRgb(d, w, h, f, v.scale, &r.width, &r.height, &r.rgb);
        r.count = n;
      });
      if (!whole || r.count <= counts_[i]) return;
      counts_[i] = r.count;
      has_fresh_[i] = 1;
    }
  }, tbb::simple_partitioner());
  return std::any_of(has_fresh_.begin(), has_fresh_.end(), [](char c) { return c != 0; });
}

void Monitor::refreshPlatesAndStatus(double now) {
  if (now - last_status_poll_ < 1.0) return;
  last_status_poll_ = now;
  for (size_t i = 0; i < views_.size(); ++i) {
    uint64_t version = 0;
    if (auto p = feed_.plate(i, &version); p && version != plate_versions_[i]) {
      plate_versions_[i] = version;
      setPlate(*p, &views_[i]);
    }
  }
  try {
    const json r = daemon::request(o_.socket, {{"cmd", "status"}}, 5);
    last_status_ = r.value("status", json::object());
    status_failures_ = 0;
  } catch (const Error& e) {
    MUGEN_CHECK(++status_failures_ < 5, o_.socket, "the daemon stopped answering: " << e.what());
    return;
  }
  // Drops and stream trouble per camera, from the daemon's counts.
  const json cams = last_status_.value("cameras", json::array());
  for (size_t i = 0; i < views_.size() && i < cams.size(); ++i) {
    auto& w = status_warnings_[i];
    w.clear();
    const json& c = cams[i];
    if (!c.value("connected", true)) w.push_back("disconnected");
    const double fps = c.value("fps", 0.0);
    if (c.value("connected", true) && fps < 0.8 * att_.fps) w.push_back("fps " + std::to_string(static_cast<int>(fps)));
    if (const uint64_t d = c.value("take_dropped", uint64_t{0})) w.push_back("dropped " + std::to_string(d));
    if (const uint64_t d = c.value("take_incomplete", uint64_t{0})) w.push_back("incomplete " + std::to_string(d));
    if (views_[i].plate_rgb.empty()) w.push_back("no background plate");
  }
}

void Monitor::update(double elapsed) {
  Stopwatch sw;
  // Cameras in parallel, as in readFrames.
  tbb::parallel_for(size_t{0}, views_.size(), [&](size_t i) {
    CameraView& v = views_[i];
    if (!has_fresh_[i]) return;
    const bool measure = has_fresh_[i] == 2;
    if (measure) {
      updateView(fresh_[i].image, o_.thresholds, &v, true);
      v.frame_count = fresh_[i].frame_count;
    } else {
      std::swap(v.rgb, reduced_[i].rgb);
      v.width = reduced_[i].width;
      v.height = reduced_[i].height;
      v.frame_count = reduced_[i].count;
    }
    ++v.frames_seen;
    if (!v.plate_rgb.empty() && v.plate_rgb.size() != v.rgb.size()) v.plate_rgb.clear();
    segmentView(o_.thresholds, &v);
    if (measure) v.image_warnings = v.warnings;
    v.warnings = v.image_warnings;
    for (const auto& w : status_warnings_[i]) v.warnings.push_back(w);
  }, tbb::simple_partitioner());
  views_s_ += sw.seconds();
  Stopwatch sc;
  std::vector<const uint8_t*> masks(views_.size(), nullptr), colours(views_.size(), nullptr);
  for (size_t i = 0; i < views_.size(); ++i)
    if (!views_[i].mask.empty() && views_[i].width == hull_->maskWidth(i) && views_[i].height == hull_->maskHeight(i)) {
      masks[i] = views_[i].mask.data();
      colours[i] = views_[i].rgb.data();
    }
  last_hull_ = hull_->carve(masks, colours);
  carve_s_ += sc.seconds();
  ++updates_;
  Stopwatch sr;
  const double turn = o_.turn_deg_s * M_PI / 180 * elapsed + (window_ ? window_->dragRadians() : 0.0);
  last_panel_ = renderHull(last_hull_, hull_->volume(), hull_->voxel(), turn, o_.hull_size, o_.hull_size);
  char caption[256];
  std::snprintf(caption, sizeof caption, "hull %zu voxels at %.0f mm, %.1f updates/s | %s, %llu sets written",
                last_hull_.occupied, 1000 * o_.voxel_m, elapsed > 0 ? updates_ / elapsed : 0.0,
                last_status_.value("recording", false) ? "recording" : "not recording",
                static_cast<unsigned long long>(last_status_.value("sets_written", uint64_t{0})));
  render_s_ += sr.seconds();
  output(last_panel_, caption, false);
}

void Monitor::output(const Image& hull_panel, const std::string& caption, bool last) {
  Stopwatch sw;
  const bool png = o_.headless && (last || (o_.png_every > 0 && updates_ % o_.png_every == 0));
  if (window_ || png) last_view_ = composeMonitor(views_, hull_panel, caption, o_.tile_width);
  if (window_) window_->show(last_view_);
  if (png) {
    char name[64];
    std::snprintf(name, sizeof name, "%06llu", static_cast<unsigned long long>(updates_));
    const std::string tag = last ? "last" : name;
    writePng(last_view_, (fs::path(o_.out_dir) / ("monitor-" + tag + ".png")).string());
    writePng(hull_panel, (fs::path(o_.out_dir) / ("hull-" + tag + ".png")).string());
    ++pngs_;
  }
  write_s_ += sw.seconds();
}

json Monitor::report(double elapsed) const {
  json cams = json::array();
  for (const auto& v : views_)
    cams.push_back({{"name", v.name},
                    {"frames_seen", v.frames_seen},
                    {"last_frame", v.frame_count},
                    {"mean", v.mean},
                    {"clipped", v.clipped},
                    {"sharpness", v.sharpness},
                    {"silhouette_share", v.silhouette_share},
                    {"has_plate", !v.plate_rgb.empty()},
                    {"warnings", v.warnings}});
  const double n = std::max<double>(1, static_cast<double>(updates_));
  json bounds = nullptr;
  if (!last_hull_.bounds.isEmpty())
    bounds = {{"min", {last_hull_.bounds.min().x(), last_hull_.bounds.min().y(), last_hull_.bounds.min().z()}},
              {"max", {last_hull_.bounds.max().x(), last_hull_.bounds.max().y(), last_hull_.bounds.max().z()}}};
  return {{"feed", att_.feed},
          {"seconds", elapsed},
          {"hull_updates", updates_},
          {"hull_updates_per_s", elapsed > 0 ? updates_ / elapsed : 0.0},
          // Processor time of the whole monitor (all its threads) per hull update: what the
          // rate would be on otherwise idle cores, as load from other work does not count here.
          {"cpu_ms_per_update", 1000 * (cpuS() - cpu_start_) / n},
          {"pngs", pngs_},
          {"hull", {{"voxel_m", o_.voxel_m}, {"grid", {hull_->nx(), hull_->ny(), hull_->nz()}},
                    {"occupied", last_hull_.occupied}, {"surface", last_hull_.surface.size()}, {"bounds", bounds}}},
          {"ms_per_update", {{"read", 1000 * read_s_ / n}, {"views", 1000 * views_s_ / n}, {"carve", 1000 * carve_s_ / n},
                             {"render", 1000 * render_s_ / n}, {"output", 1000 * write_s_ / n}}},
          {"cameras", cams},
          {"daemon_status", last_status_}};
}

int Monitor::run() {
  if (o_.headless) {
    MUGEN_CHECK(!o_.out_dir.empty(), "monitor --headless", "needs --out DIR for its PNGs");
    fs::create_directories(o_.out_dir);
  } else {
    window_ = std::make_unique<MonitorWindow>(4 * (o_.tile_width + 4) + o_.hull_size + 8, o_.hull_size + 40);
  }
  cpu_start_ = cpuS();
  const double start = nowS(), period = 1.0 / std::max(0.1, o_.rate_hz);
  double next = start;
  while (!g_stop && !(window_ && window_->closed())) {
    const double now = nowS();
    if (o_.seconds > 0 && now - start >= o_.seconds) break;
    // The daemon copies frames in at most every 3/4 period, so one is there at each update.
    feed_.heartbeat(0.75 * period);
    refreshPlatesAndStatus(now);
    if (now < next) {
      std::this_thread::sleep_for(std::chrono::duration<double>(std::min(next - now, 0.05)));
      continue;
    }
    Stopwatch sr;
    const bool any = readFrames();
    read_s_ += sr.seconds();
    if (!any) {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
      continue;
    }
    next = std::max(next + period, nowS() - period);
    update(nowS() - start);
  }
  const double elapsed = nowS() - start;
  if (o_.headless && updates_ > 0) output(last_panel_, "final", true);
  const json r = report(elapsed);
  writeReport(o_.report, r);
  spdlog::info("monitor: {} hull updates in {:.1f} s ({:.1f}/s)", updates_, elapsed, updates_ / std::max(elapsed, 1e-9));
  return 0;
}

}  // namespace

int runMonitor(const MonitorOptions& options) {
  g_stop = false;
  ::signal(SIGINT, onSignal);
  ::signal(SIGTERM, onSignal);
  Monitor m(options);
  return m.run();
}

void addMonitorCommand(CLI::App& app) {
  auto o = std::make_shared<MonitorOptions>();
  o->socket = daemon::kDefaultSocket;
  auto* c = app.add_subcommand("monitor", "live view beside the daemon: camera tiles with silhouettes and warnings, "
                                          "a coarse coloured hull of the performer");
  c->add_option("--socket", o->socket, "the daemon's control socket")->capture_default_str();
  c->add_option("--rig", o->rig, "rig.json to carve with (default: the daemon's)")->check(CLI::ExistingFile);
  c->add_option("--voxel", o->voxel_m, "hull voxel size, metres")->capture_default_str()->check(CLI::Range(0.005, 0.5));
  c->add_option("--rate", o->rate_hz, "hull updates per second to aim for")->capture_default_str()->check(CLI::Range(0.5, 60.0));
  c->add_flag("--headless", o->headless, "no window: write PNGs to --out");
  c->add_option("--out", o->out_dir, "headless: folder for monitor-N.png and hull-N.png");
  c->add_option("--png-every", o->png_every, "headless: a PNG every N hull updates (0: only the last)")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  c->add_option("--seconds", o->seconds, "stop after this long (0: until interrupted)")->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  c->add_option("--tile-width", o->tile_width, "camera tile width, pixels")->capture_default_str()->check(CLI::Range(64, 1024));
  c->add_option("--hull-size", o->hull_size, "hull panel side, pixels")->capture_default_str()->check(CLI::Range(64, 2048));
  c->add_option("--turn", o->turn_deg_s, "hull view turn rate, degrees per second")->capture_default_str();
  c->add_option("--silhouette-diff", o->thresholds.silhouette_diff, "level difference from the plate that counts as performer")
      ->capture_default_str()->check(CLI::Range(1, 255));
  c->add_option("--min-sharpness", o->thresholds.min_sharpness, "warn below this mean |Laplacian|")->capture_default_str();
  c->add_option("--report", o->report, "write a JSON summary here");
  c->callback([o] {
    const int rc = runMain("capture", [&] { return runMonitor(*o); });
    if (rc) throw CLI::RuntimeError(rc);
  });
}

}  // namespace mugen::capture::monitor
