// `mugen-preprocess submit` (preprocessing as Slurm jobs) and `mugen-preprocess merge` (chunks
// into one clip); docs/cluster.md.
#pragma once

#include "core/cli_fwd.h"

namespace mugen::cluster {

void addSubmitCommand(CLI::App& app);
void addMergeCommand(CLI::App& app);

}  // namespace mugen::cluster
