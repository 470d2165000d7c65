#include "runtime/program.h"

#include <CLI/CLI.hpp>

#include "core/cli.h"

namespace mugen::runtime {

int programMain(int argc, char** argv) {
  CLI::App app{
      "mugen-runtime: plays a motion graph as an endless free-viewpoint performance, in stereo "
      "or headless, switching motion when a visitor touches the avatar."};
  // Playback and its options are registered here as they are built.
  CLI11_PARSE(app, argc, argv);
  return 0;
}

}  // namespace mugen::runtime
