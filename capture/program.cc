#include "capture/program.h"

#include <CLI/CLI.hpp>

#include "capture/calibrate/commands.h"
#include "capture/cli/commands.h"
#include "capture/import/import.h"
#include "capture/monitor/monitor.h"
#include "capture/studio/commands.h"
#include "core/cli.h"

namespace mugen::capture {

int programMain(int argc, char** argv) {
  CLI::App app{
      "mugen-capture: records calibrated multi-camera takes (real cameras through Aravis or V4L2, "
      "or the virtual studio), calibrates rigs and imports existing footage."};
  app.require_subcommand(1);
  // Subcommands are registered here as they are built.
  studio::addStudioCommands(app);
  // `record --backend sim` (the virtual studio) rides on capture's `record --config`.
  registerRecordBackend({"sim", studio::addSimRecordOptions, studio::runSimRecord});
  addCaptureCommands(app);
  monitor::addMonitorCommand(app);
  importer::addImportCommand(app);
  calib::addCalibrateCommands(app);
  CLI11_PARSE(app, argc, argv);
  return 0;
}

}  // namespace mugen::capture
