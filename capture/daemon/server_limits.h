// What the daemon allows one control connection, so that no client can starve the others.
#pragma once

#include <cstddef>

namespace mugen::capture::daemon {

constexpr size_t kMaxClients = 256;                   // connections held at once; more are refused
constexpr int kListenBacklog = 128;                   // connections queued before accept
constexpr size_t kMaxPendingReplyBytes = 1 << 20;     // replies a client has not read: then cut off
constexpr double kClientIdleTimeoutS = 60;            // no byte either way for this long: closed

}  // namespace mugen::capture::daemon
