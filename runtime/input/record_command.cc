#include "runtime/input/record_command.h"

#include <CLI/CLI.hpp>
#include <chrono>
#include <csignal>
#include <memory>
#include <spdlog/spdlog.h>
#include <thread>

#include "core/cli.h"
#include "core/error.h"
#include "core/progress.h"
#include "core/report.h"
#include "runtime/input/hid_source.h"
#include "runtime/input/replay.h"

namespace mugen::runtime::input {

namespace {

volatile std::sig_atomic_t g_stop = 0;
void onSignal(int) { g_stop = 1; }

struct RecordArgs {
  std::string device, out, config, report;
  double seconds = 10;
};

int record(const RecordArgs& a) {
  InputConfig cfg = a.config.empty() ? InputConfig{} : loadInteractionConfig(a.config).input;
  cfg.device = parseDeviceKind(a.device);
  MUGEN_CHECK(a.seconds > 0, "--seconds", "must be positive");
  HidSource source(cfg);
  RecordingWriter writer(a.out, cfg.device);
  std::signal(SIGINT, onSignal);
  using Clock = std::chrono::steady_clock;
  const Clock::time_point start = Clock::now();
  std::vector<TimedReport> batch;
  spdlog::info("recording {} for {} s into {} (Ctrl-C stops early)", a.device, a.seconds, a.out);
  double now = 0;
  while (!g_stop && (now = std::chrono::duration<double>(Clock::now() - start).count()) < a.seconds) {
    batch.clear();
    source.poll(now, batch);
    for (const TimedReport& r : batch) writer.append(r);
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  writer.commit();
  writeReport(a.report, {{"device", a.device}, {"seconds", now}, {"reports", writer.count()},
                         {"connects", source.connects()}, {"losses", source.losses()},
                         {"out", a.out}});
  spdlog::info("recorded {} reports ({} connects, {} losses)", writer.count(), source.connects(), source.losses());
  return 0;
}

}  // namespace

void addRecordInputCommand(CLI::App& app) {
  auto args = std::make_shared<RecordArgs>();
  CLI::App* c = app.add_subcommand("record-input", "record a HID device's report stream with timing");
  c->add_option("--device", args->device, "hydra, spacemouse, pen or glove")
      ->required()
      ->check(CLI::IsMember({"hydra", "spacemouse", "pen", "glove"}));
  c->add_option("--seconds", args->seconds, "how long to record (default 10)");
  c->add_option("--out", args->out, "recording (JSON lines, docs/input.md)")->required();
  c->add_option("--config", args->config, "runtime config whose \"input\" section adds device ids");
  c->add_option("--report", args->report, "write a JSON summary here");
  c->callback([args] {
    const int rc = runMain("runtime", [args] { return record(*args); });
    if (rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace mugen::runtime::input
