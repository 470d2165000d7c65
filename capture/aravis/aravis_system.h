// Process-wide Aravis setup: which interfaces are enabled. Broadcast discovery is forbidden on
// shared networks, so with discovery off only interfaces that never broadcast stay enabled and
// GigE cameras are opened directly by address.
#pragma once

#include <string>
#include <vector>

namespace mugen::capture::aravis {

// interfaces: ids to enable ("GigEVision", "USB3Vision", "Fake"); empty means GigEVision and
// USB3Vision. With discovery off, GigEVision is disabled for discovery (cameras named by address
// still open). Idempotent; call before opening any camera.
void configureInterfaces(const std::vector<std::string>& interfaces, bool discovery);

// The cameras that discovery finds (device id, serial, address, model). Broadcasts on every
// enabled interface: only call with discovery on.
struct DiscoveredCamera {
  std::string id, serial, address, model, protocol;
};
std::vector<DiscoveredCamera> discover();

}  // namespace mugen::capture::aravis
