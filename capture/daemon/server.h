// `mugen-capture serve`: owns the studio's cameras through a Recorder and answers the control
// protocol (capture/daemon/protocol.h) on a Unix domain socket until SIGTERM or SIGINT, which
// finish a take in progress before exiting.
#pragma once

#include <string>

#include "capture/config/studio_config.h"

namespace mugen::capture::daemon {

int serve(const StudioConfig& config, const std::string& socket_path);

}  // namespace mugen::capture::daemon
