// `mugen-preprocess reconstruct` and `mugen-preprocess export` (docs/reconstruction.md).
#pragma once

#include "core/cli_fwd.h"

namespace mugen::reconstruct {

void addReconstructCommand(CLI::App& app);
void addExportCommand(CLI::App& app);

}  // namespace mugen::reconstruct
