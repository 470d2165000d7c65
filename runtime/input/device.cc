#include "runtime/input/device.h"

#include "core/error.h"
#include "runtime/input/hydra/hydra.h"
#include "runtime/input/spacemouse/spacemouse.h"

namespace mugen::runtime::input {

DeviceKind parseDeviceKind(const std::string& s) {
  if (s == "hydra") return DeviceKind::kHydra;
  if (s == "spacemouse") return DeviceKind::kSpaceMouse;
  if (s == "pen") return DeviceKind::kPen;
  if (s == "glove") return DeviceKind::kGlove;
  throw Error("device", "unknown input device '" + s + "' (hydra, spacemouse, pen, glove)");
}

const char* deviceKindName(DeviceKind k) {
  switch (k) {
    case DeviceKind::kHydra: return "hydra";
    case DeviceKind::kSpaceMouse: return "spacemouse";
    case DeviceKind::kPen: return "pen";
    case DeviceKind::kGlove: return "glove";
  }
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
