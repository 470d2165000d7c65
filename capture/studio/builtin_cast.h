// `mugen-capture cast`: the seeded built-in performers, listed and rendered into a picture sheet.
#pragma once

#include "core/cli_fwd.h"

namespace mugen::studio {

void addCastCommand(CLI::App& app);

}  // namespace mugen::studio
