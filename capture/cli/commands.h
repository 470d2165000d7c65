// mugen-capture's camera subcommands: serve, the daemon clients (cameras, status, background,
// start, stop), record and recover.
//
// `record` is shared with the virtual studio: `record --config STUDIO.json ...` records real
// cameras here; `record --backend NAME ...` runs a backend registered with
// registerRecordBackend() (the virtual studio registers "sim").
#pragma once

#include <functional>
#include <string>

#include "core/cli_fwd.h"

namespace mugen::capture {

void addCaptureCommands(CLI::App& app);

// A record backend adds its own options to the `record` subcommand and runs when
// `--backend NAME` is given. Register before addCaptureCommands().
struct RecordBackend {
  std::string name;
  std::function<void(CLI::App& record)> add_options;
  std::function<int()> run;
};
void registerRecordBackend(RecordBackend backend);

}  // namespace mugen::capture
