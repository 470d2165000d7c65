// The virtual studio's subcommands of mugen-capture:
//   motions   lists an actor's motions and durations
//   cast      lists seeded built-in performers and renders their picture sheet
//   make-rig  writes a ring rig (the studio's config/rig-studio*.json come from it)
//   record --backend sim ...  records a take (the options below, added to capture's `record`)
#pragma once

#include "core/cli_fwd.h"

namespace mugen::studio {

void addStudioCommands(CLI::App& app);

// `record --backend sim`: adds --actor --motion --fps --start --height --place --rig --noise
// --samples --seed --no-masks to `record` (which owns --frames --out --report); run() records
// with them. These two are what capture's registerRecordBackend() takes.
void addSimRecordOptions(CLI::App& record);
int runSimRecord();

// A `record` subcommand of its own for when capture's is not registered (it then also owns
// --backend, --frames, --out and --report).
void addStandaloneRecordCommand(CLI::App& app);

}  // namespace mugen::studio
