#pragma once

#include "core/cli_fwd.h"

namespace mugen::runtime::input {

// `mugen-runtime record-input --device D [--seconds S] --out FILE`: records a live device's
// report stream with arrival times (format in replay.h and docs/input.md).
void addRecordInputCommand(CLI::App& app);

}  // namespace mugen::runtime::input
