// 3Dconnexion SpaceMouse / SpaceNavigator: 6-DoF relative motion (a puck pushed and twisted)
// and buttons. Report id 1: translation x y z, 3 x int16 LE (7 bytes); newer models send
// translation and rotation together in one 13-byte id-1 report. Report id 2: rotation rx ry rz,
// 3 x int16 LE. Report id 3: buttons, a little-endian bit mask of 1..4 bytes.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <optional>
#include <vector>

namespace mugen::runtime::input::spacemouse {

constexpr uint16_t kVendorLogitech = 0x046d;   // older models
constexpr uint16_t kVendor3Dconnexion = 0x256f;
constexpr std::array<uint16_t, 5> kLogitechProducts = {0xc626, 0xc627, 0xc628, 0xc62b, 0xc603};
constexpr std::array<uint16_t, 4> k3DconnexionProducts = {0xc62e, 0xc62f, 0xc631, 0xc635};

constexpr uint8_t kReportTranslation = 1;
constexpr uint8_t kReportRotation = 2;
constexpr uint8_t kReportButtons = 3;
constexpr size_t kAxisReportSize = 7;       // id + 3 x int16
constexpr size_t kCombinedReportSize = 13;  // id + 6 x int16
constexpr size_t kMaxButtonBytes = 4;
constexpr int kAxisLimit = 350;  // the puck's full deflection is about +-350 counts

struct Report {
  std::optional<Eigen::Vector3d> translation;  // counts / kAxisLimit, about [-1, 1]
  std::optional<Eigen::Vector3d> rotation;
  std::optional<uint32_t> buttons;
};

// nullopt for unknown ids and lengths that do not match the id.
std::optional<Report> parse(const uint8_t* data, size_t size);
std::vector<uint8_t> encodeAxes(uint8_t id, const std::array<int16_t, 3>& counts);

}  // namespace mugen::runtime::input::spacemouse
