#pragma once

namespace mugen::runtime {

// mugen-runtime: parses the command line (CLI11, --help on every subcommand) and runs it.
int programMain(int argc, char** argv);

}  // namespace mugen::runtime
