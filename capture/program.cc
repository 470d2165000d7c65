#include "capture/program.h"

#include <CLI/CLI.hpp>

#include "capture/cli/commands.h"
#include "core/cli.h"

namespace mugen::capture {

int programMain(int argc, char** argv) {
  CLI::App app{
      "mugen-capture: records calibrated multi-camera takes (real cameras through Aravis or V4L2, "
      "or the virtual studio), calibrates rigs and imports existing footage."};
  app.require_subcommand(1);
  // Subcommands are registered here as they are built.
  addCaptureCommands(app);
  CLI11_PARSE(app, argc, argv);
  return 0;
}

}  // namespace mugen::capture
