#include "capture/cli/commands.h"

#include <signal.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <vector>

#include "capture/daemon/protocol.h"
#include "capture/daemon/server.h"
#include "capture/recorder/recorder.h"
#include "core/cli.h"
#include "core/error.h"
#include "core/progress.h"
#include "core/report.h"
#include "core/take.h"
#include "core/take_recompress.h"
#include "core/utf8.h"

using nlohmann::json;

namespace mugen::capture {

namespace {

std::vector<RecordBackend>& backends() {
  static std::vector<RecordBackend> b;
  return b;
}

std::atomic<bool> g_interrupted{false};
void onInterrupt(int) { g_interrupted = true; }

// Prints a daemon answer; an {"ok": false} answer becomes the program's error.
int clientCall(const std::string& socket, const json& req, const std::string& report) {
  Stopwatch sw;
  const json resp = daemon::request(socket, req);
  if (!resp.value("ok", false)) throw Error(socket, resp.value("error", std::string("request failed")));
  std::cout << dumpJson(resp, 2) << "\n";
  json r = resp;
  r["seconds"] = sw.seconds();
  writeReport(report, r);
  return 0;
}

int runRecord(const std::string& config_path, uint32_t frames, const std::string& out,
              const std::string& report) {
  ::signal(SIGXFSZ, SIG_IGN);  // a file-size limit must fail the write, not kill the recorder
  ::signal(SIGINT, onInterrupt);
  ::signal(SIGTERM, onInterrupt);
  Stopwatch sw;
  const StudioConfig cfg = StudioConfig::load(config_path);
  Rig rig;
  if (!cfg.rig.empty()) rig = Rig::load(cfg.rig);
  Recorder rec(cfg, rig);
  rec.start(/*require_all=*/true);
  // Let every stream settle (first frames come at odd times) before set 0.
  MUGEN_CHECK(rec.waitStreaming(3, 10), config_path, "not every camera delivered frames within 10 s");
  rec.startTake(out, frames);
  {
    Progress progress("record " + out, frames);
    size_t shown = 0;
    const double limit = frames / cfg.fps * 3 + 30;  // a stalled camera must not hang us forever
    while (!rec.waitTakeEnded(0.2)) {
      const auto st = rec.status();
      const size_t done = st.value("sets_written", uint64_t{0});
      if (done > shown) progress.tick(done - shown), shown = done;
      if (g_interrupted || sw.seconds() > limit) break;
    }
    progress.finish();
  }
  auto info = rec.stopTake();
  rec.shutdown();
  MUGEN_CHECK(info, out, "the take did not start");
  json r = {{"take", out},
            {"status", info->status},
            {"error", info->error},
            {"frame_count", info->frame_count},
            {"dropped_sets", info->dropped_sets},
            {"incomplete_sets", info->incomplete_sets.size()},
            {"seconds", sw.seconds()}};
  json cams = json::array();
  for (const auto& c : info->cameras)
    cams.push_back({{"name", c.name}, {"frames", c.frames_recorded}, {"dropped", c.dropped}, {"incomplete", c.incomplete}});
  r["cameras"] = cams;
  writeReport(report, r);
  std::cout << dumpJson(r, 2) << "\n";
  if (info->status != "complete") throw Error(out, "take " + info->status + ": " + info->error);
  if (info->frame_count < frames)
    throw Error(out, "only " + std::to_string(info->frame_count) + " of " + std::to_string(frames) +
                         " frame sets were recorded" + (g_interrupted ? " (interrupted)" : " (cameras stalled)"));
  return 0;
}

// What the subcommands' options write into (one set: a command line runs one subcommand).
struct CommandOptions {
  std::string config, socket = daemon::kDefaultSocket, report, take, out, dir, backend;
  std::string codec = frameEncodingName(defaultFrameEncoding());
  uint32_t frames = 0;
  int bg_frames = 30;
};

void addRecoverCommand(CLI::App& app, const std::shared_ptr<CommandOptions>& o) {
  auto* recover = app.add_subcommand("recover", "make a take readable after a crash: rebuild its index and take.json");
  recover->add_option("TAKE_DIR", o->dir, "the take folder")->required()->check(CLI::ExistingDirectory);
  recover->add_option("--report", o->report, "write a JSON summary here");
  recover->callback([o] {
    const int rc = runMain("capture", [&] {
      Stopwatch sw;
      const RecoverResult r = recoverTake(o->dir);
      const TakeReader reader(o->dir);  // proves the result reads
      json j = {{"take", o->dir},
                {"frame_sets", r.frame_sets},
                {"frames", r.frames},
                {"discarded_bytes", r.discarded_bytes},
                {"incomplete_sets", reader.info().incomplete_sets.size()},
                {"seconds", sw.seconds()}};
      writeReport(o->report, j);
      std::cout << dumpJson(j, 2) << "\n";
      return 0;
    });
    if (rc) throw CLI::RuntimeError(rc);
  });
}

void addRecompressCommand(CLI::App& app, const std::shared_ptr<CommandOptions>& o) {
  auto* recompress = app.add_subcommand(
      "recompress", "rewrite a take's frames with another codec; every frame is checked before the swap");
  recompress->add_option("TAKE_DIR", o->dir, "the take folder")->required()->check(CLI::ExistingDirectory);
  recompress->add_option("--codec", o->codec, "raw, zstd, zstd+left, zstd+up, lz4, lz4+left, ... (\":LEVEL\" optional)")
      ->capture_default_str();
  recompress->add_option("--report", o->report, "write a JSON summary here");
  recompress->callback([o] {
    const int rc = runMain("capture", [&] {
      FrameEncoding enc;
      MUGEN_CHECK(parseFrameEncoding(o->codec, &enc), "recompress --codec", "unknown frame codec \"" << o->codec << "\"");
      std::unique_ptr<Progress> progress;
      const RecompressResult r = recompressTake(o->dir, enc, [&](size_t done, size_t total) {
        if (!progress) progress = std::make_unique<Progress>("recompress " + o->dir, total);
        progress->tick();
        (void)done;
      });
      if (progress) progress->finish();
      json j = {{"take", o->dir},
                {"codec", frameEncodingName(enc)},
                {"frame_sets", r.frame_sets},
                {"frames", r.frames},
                {"bytes_before", r.bytes_before},
                {"bytes_after", r.bytes_after},
                {"raw_payload_bytes", r.raw_payload_bytes},
                {"ratio", r.raw_payload_bytes ? static_cast<double>(r.bytes_after) / r.raw_payload_bytes : 1.0},
                {"seconds", r.seconds}};
      writeReport(o->report, j);
      std::cout << dumpJson(j, 2) << "\n";
      return 0;
    });
    if (rc) throw CLI::RuntimeError(rc);
  });
}

}  // namespace

void registerRecordBackend(RecordBackend backend) { backends().push_back(std::move(backend)); }

void addCaptureCommands(CLI::App& app) {
  auto socket_opt = [](CLI::App* c, std::string* s) {
    c->add_option("--socket", *s, "the daemon's control socket")->capture_default_str();
  };
  auto o = std::make_shared<CommandOptions>();

  auto* serve = app.add_subcommand("serve", "the capture daemon: owns the cameras, records takes on request");
  serve->add_option("--config", o->config, "studio config (JSON)")->required()->check(CLI::ExistingFile);
  serve->add_option("--socket", o->socket, "control socket (default: the config's \"socket\")");
  serve->add_option("--report", o->report, "write a JSON summary here");
  serve->callback([o] {
    const int rc = runMain("capture", [&] {
      Stopwatch sw;
      auto cfg = StudioConfig::load(o->config);
      const std::string sock = o->socket != daemon::kDefaultSocket ? o->socket : cfg.socket;
      const int rc = daemon::serve(cfg, sock);
      writeReport(o->report, {{"socket", sock}, {"cameras", cfg.cameras.size()}, {"seconds", sw.seconds()}});
      return rc;
    });
    if (rc) throw CLI::RuntimeError(rc);
  });

  auto client = [&](const char* name, const char* help, std::function<json()> req) {
    auto* c = app.add_subcommand(name, help);
    socket_opt(c, &o->socket);
    c->add_option("--report", o->report, "write the daemon's answer here as JSON");
    return std::make_pair(c, req);
  };
  for (auto [c, req] : {client("cameras", "list the daemon's cameras and whether they are connected",
                               [] { return json{{"cmd", "cameras"}}; }),
                        client("status", "frame rate, drops and temperature per camera; free disk and minutes left",
                               [] { return json{{"cmd", "status"}}; }),
                        client("stop", "finish the take being recorded", [] { return json{{"cmd", "stop"}}; })}) {
    c->callback([o, req] {
      const int rc = runMain("capture", [&] { return clientCall(o->socket, req(), o->report); });
      if (rc) throw CLI::RuntimeError(rc);
    });
  }
  auto* bg = app.add_subcommand("background", "record N frames per camera of the empty volume; their median is the plate");
  socket_opt(bg, &o->socket);
  bg->add_option("--frames", o->bg_frames, "frames per camera")->capture_default_str()->check(CLI::Range(1, 1000));
  bg->add_option("--report", o->report, "write the daemon's answer here as JSON");
  bg->callback([o] {
    const int rc = runMain("capture", [&] {
      return clientCall(o->socket, {{"cmd", "background"}, {"frames", o->bg_frames}}, o->report);
    });
    if (rc) throw CLI::RuntimeError(rc);
  });
  auto* start = app.add_subcommand("start", "start recording a take in the studio's takes folder");
  socket_opt(start, &o->socket);
  start->add_option("--take", o->take, "take name (letters, digits, _ - .)")->required();
  start->add_option("--report", o->report, "write the daemon's answer here as JSON");
  start->callback([o] {
    const int rc = runMain("capture", [&] { return clientCall(o->socket, {{"cmd", "start"}, {"take", o->take}}, o->report); });
    if (rc) throw CLI::RuntimeError(rc);
  });

  auto* record = app.add_subcommand(
      "record", "record one take without a daemon: real cameras (--config) or a registered backend (--backend)");
  record->add_option("--config", o->config, "studio config (JSON): record its cameras")->check(CLI::ExistingFile);
  std::string names;
  for (const auto& b : backends()) names += (names.empty() ? "" : ", ") + b.name;
  record->add_option("--backend", o->backend, "record through a backend instead: " + (names.empty() ? std::string("none registered") : names));
  record->add_option("--frames", o->frames, "frame sets to record")->check(CLI::Range(1u, 100000000u));
  record->add_option("--out", o->out, "take folder to create");
  record->add_option("--report", o->report, "write a JSON summary here");
  for (auto& b : backends())
    if (b.add_options) b.add_options(*record);
  record->callback([o] {
    const int rc = runMain("capture", [&]() -> int {
      if (!o->backend.empty()) {
        MUGEN_CHECK(o->config.empty(), "record", "give --config (real cameras) or --backend, not both");
        for (auto& b : backends())
          if (b.name == o->backend) return b.run();
        throw Error("record --backend", "unknown backend \"" + o->backend + "\"");
      }
      MUGEN_CHECK(!o->config.empty(), "record", "needs --config STUDIO.json (or --backend NAME)");
      MUGEN_CHECK(o->frames > 0, "record --frames", "needs the number of frame sets to record");
      MUGEN_CHECK(!o->out.empty(), "record --out", "needs the take folder to create");
      return runRecord(o->config, o->frames, o->out, o->report);
    });
    if (rc) throw CLI::RuntimeError(rc);
  });

  addRecoverCommand(app, o);
  addRecompressCommand(app, o);
}

}  // namespace mugen::capture
