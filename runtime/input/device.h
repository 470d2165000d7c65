// The device profiles the runtime knows, and the USB ids each is found by.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace mugen::runtime::input {

enum class DeviceKind { kHydra, kSpaceMouse, kPen, kGlove };
DeviceKind parseDeviceKind(const std::string& s);  // throws mugen::Error
const char* deviceKindName(DeviceKind k);

struct UsbId {
  uint16_t vendor = 0, product = 0;  // product 0: any product of the vendor
};
// Built-in ids; the config may add more (pens and gloves vary by maker).
std::vector<UsbId> knownIds(DeviceKind k);

}  // namespace mugen::runtime::input
