// The virtual studio's light, defined once: the renderer fills its shader uniforms from these
// structs and constants (renderer.cc), and the ground truth's lit colours (litActorColours) are
// the same model evaluated in C++. docs/virtual-studio.md "Shading".
//
// Model, per actor vertex with albedo A (sRGB 0..1), position p, normal n:
//   E(v) = mix(ground, sky, n.z / 2 + 1/2) + key * max(n . -key_dir, 0) * v
//          + sum over the 4 fill lamps of fill * max(n . l, 0) / (1 + d^2)      (linear light)
//   colour = clamp(A * mix(E(0)^(1/2.2), E(1)^(1/2.2), V), 0, 1)
// where V is the key light's visibility: percentage-closer filtering of a shadow map fitted to the
// actor, looked up kActorShadowOffsetM off the surface along n. Nothing depends on the viewer
// except the side of the surface that is lit: the renderer lights the side the camera sees (n is
// flipped when it faces away), the ground truth lights the side the normal points to, which is the
// side every camera sees on a closed, outward-wound surface.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/mesh.h"

namespace mugen::studio {

struct StudioLight {
  Eigen::Vector3d key_dir = Eigen::Vector3d(0.35, 0.2, -1.0).normalized();  // light -> scene
  Eigen::Vector3f key_color = {1.05f, 0.98f, 0.9f};
  Eigen::Vector3f sky_color = {0.30f, 0.31f, 0.34f};
  Eigen::Vector3f ground_color = {0.13f, 0.11f, 0.10f};
  Eigen::Vector3f fill_color = {0.55f, 0.55f, 0.52f};
  std::array<Eigen::Vector3f, 4> fill_pos;  // lamps under the ceiling, one near each corner

  // The studio's lamps for a room box (floor at z = 0).
  static StudioLight forRoom(const Eigen::AlignedBox3d& room_box);
};

// Percentage-closer filtering taps (a Poisson disk, units of the PCF radius).
inline constexpr int kPoissonTaps = 12;
extern const std::array<Eigen::Vector2f, kPoissonTaps> kPoisson;
inline constexpr int kActorShadowTaps = 4;   // per fragment on the actor
inline constexpr int kFloorShadowTaps = 12;  // the floor under the actor: a softer, smoother edge
// The actor looks its shadow up this far off its surface so that it does not shadow itself where
// it is lit (acne), while arms still shadow the torso.
inline constexpr double kActorShadowOffsetM = 0.015;

// The key light's orthographic shadow box, fitted around the actor each frame.
struct ShadowProjection {
  Eigen::Matrix4d shadow_from_world = Eigen::Matrix4d::Identity();  // world -> [0,1]^3
  double pcf_radius = 0;  // in shadow-map uv units
  // The box in the light's frame (rows side, up, key_dir of light_from_world): the floor patch
  // the shadow can fall on is where it meets z = 0.
  Eigen::Matrix3d light_from_world = Eigen::Matrix3d::Identity();
  Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();
};

ShadowProjection fitShadow(const StudioLight& light, const Mesh& caster, double softness_m);

// Irradiance with albedo 1 (linear light), key light weighted by `key_visibility` in [0, 1].
Eigen::Vector3d irradiance(const StudioLight& light, const Eigen::Vector3d& p,
                           const Eigen::Vector3d& n, double key_visibility);

// The renderer's shadow map on the CPU: the caster rasterized orthographically at texel centres
// (depth = shadow z in [0, 1], 1 where empty), looked up as a GL_LEQUAL comparison sampler with
// bilinear filtering and clamp to edge.
class KeyShadowMap {
 public:
  KeyShadowMap(const Mesh& caster, const ShadowProjection& projection, int size);
  // Fraction of the key light reaching p (1 lit, 0 shadowed), over the first `taps` Poisson taps.
  double visibility(const Eigen::Vector3d& p, int taps) const;

 private:
  double compareBilinear(double u, double v, double ref) const;
  ShadowProjection proj_;
  int size_;
  std::vector<float> depth_;
};

struct ShadowSettings {
  int map_size = 2048;
  double softness_m = 0.025;  // PCF radius on the receiver
};

// The colour the studio's cameras record for each vertex of `actor` (its colours are the albedo,
// sRGB): the model above with the shadow the actor casts on itself. Thread-safe, no GL.
std::vector<Rgb> litActorColours(const Mesh& actor, const StudioLight& light,
                                 const ShadowSettings& shadow);

}  // namespace mugen::studio
