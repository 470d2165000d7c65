#pragma once

namespace mugen::capture {

// mugen-capture: parses the command line (CLI11, --help on every subcommand) and runs it.
int programMain(int argc, char** argv);

}  // namespace mugen::capture
