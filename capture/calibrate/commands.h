// mugen-capture's calibration subcommands:
//   calibrate intrinsics --images DIR --board SPEC --out CAMERA.json
//   calibrate extrinsics --take TAKE_DIR --board SPEC --intrinsics DIR --out RIG.json
//   record-calibration   the virtual studio's calibration take and intrinsics images
#pragma once

#include "core/cli_fwd.h"

namespace mugen::calib {

void addCalibrateCommands(CLI::App& app);

}  // namespace mugen::calib
