#include "preprocess/program.h"

#include <CLI/CLI.hpp>

#include "core/cli.h"
#include "preprocess/cluster/cluster_commands.h"
#include "preprocess/link/link_command.h"
#include "preprocess/reconstruct/commands.h"
#include "preprocess/skeleton/skeleton_command.h"

namespace mugen::preprocess {

int programMain(int argc, char** argv) {
  CLI::App app{
      "mugen-preprocess: reconstructs takes into clips (silhouettes, visual hull, coloured mesh, "
      "skeleton per frame) and links clips into a motion graph with transition clips."};
  app.require_subcommand(1);
  // Subcommands are registered here as they are built.
  link::addLinkCommand(app);
  reconstruct::addReconstructCommand(app);
  reconstruct::addExportCommand(app);
  skeleton::addSkeletonCommand(app);
  cluster::addSubmitCommand(app);
  cluster::addMergeCommand(app);
  CLI11_PARSE(app, argc, argv);
  return 0;
}

}  // namespace mugen::preprocess
