#include "capture/program.h"

#include <CLI/CLI.hpp>

#include "capture/import/import.h"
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
  // The virtual studio's `record --backend sim`. Once capture's own `record` (--config, with
  // registerRecordBackend) is registered here, replace this line by
  //   registerRecordBackend({"sim", studio::addSimRecordOptions, studio::runSimRecord});
  // placed before addCaptureCommands(app): two `record` subcommands cannot coexist.
  studio::addStandaloneRecordCommand(app);
  importer::addImportCommand(app);
  CLI11_PARSE(app, argc, argv);
  return 0;
}

}  // namespace mugen::capture
