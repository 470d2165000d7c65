#include "runtime/input/device.h"

#include <utility>

#include "core/error.h"
#include "runtime/input/hydra/hydra.h"
#include "runtime/input/spacemouse/spacemouse.h"

namespace mugen::runtime::input {

namespace {

// Every device kind with the name configs and recordings give it.
constexpr std::pair<DeviceKind, const char*> kDeviceNames[] = {
    {DeviceKind::kHydra, "hydra"}, {DeviceKind::kSpaceMouse, "spacemouse"}, {DeviceKind::kPen, "pen"},
    {DeviceKind::kGlove, "glove"}};

}  // namespace

DeviceKind parseDeviceKind(const std::string& s) {
  for (const auto& [kind, name] : kDeviceNames)
    if (s == name) return kind;
  throw Error("device", "unknown input device '" + s + "' (hydra, spacemouse, pen, glove)");
}

const char* deviceKindName(DeviceKind k) {
  for (const auto& [kind, name] : kDeviceNames)
    if (kind == k) return name;
  return "?";
}

std::vector<UsbId> knownIds(DeviceKind k) {
  std::vector<UsbId> ids;
  switch (k) {
    case DeviceKind::kHydra:
      ids.push_back({hydra::kVendorId, hydra::kProductId});
      break;
    case DeviceKind::kSpaceMouse:
      for (uint16_t p : spacemouse::kLogitechProducts) ids.push_back({spacemouse::kVendorLogitech, p});
      for (uint16_t p : spacemouse::k3DconnexionProducts) ids.push_back({spacemouse::kVendor3Dconnexion, p});
      break;
    case DeviceKind::kPen:
      ids.push_back({0x056a, 0});  // Wacom
      break;
    case DeviceKind::kGlove:
      ids.push_back({0x5d70, 0});  // 5DT
      break;
  }
  return ids;
}

}  // namespace mugen::runtime::input
