// Renders the virtual studio through a calibrated rig: every camera's intrinsics with its lens
// distortion (applied per vertex on finely tessellated geometry, so silhouettes land where
// Camera::project puts them), a textured, lit room, the actor shaded with a soft shadow (shadow
// map with PCF) on the floor and walls, and optional sensor noise. EGL offscreen: no X server.
// GL stays inside renderer.cc.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Geometry>  // before core/mesh.h (AlignedBox3f)

#include "capture/studio/actor.h"
#include "capture/studio/lighting.h"
#include "capture/studio/room.h"
#include "core/image.h"
#include "core/rig.h"

namespace mugen::studio {

struct RenderOptions {
  int samples = 4;            // MSAA samples per pixel (1: none)
  double noise_sigma = 0;     // Gaussian sensor noise, standard deviation in 8-bit levels
  uint32_t seed = 1;          // noise and texture seed: the same seed gives the same pictures
  int shadow_map_size = 2048;
  double shadow_softness_m = 0.025;  // PCF radius on the receiver, metres
  int texture_size = 1024;
};

struct CameraView {
  Image color;  // RGB8, camera's size
  Image mask;   // Mono8: 255 where the actor covers the pixel centre (half the samples), else 0
};

class StudioRenderer {
 public:
  // Creates its own EGL context (current on the constructing thread; render from that thread).
  // Throws mugen::Error when the rig is unusable (no cameras, a folding lens) or GL fails.
  StudioRenderer(const Rig& rig, const RenderOptions& options = {});
  ~StudioRenderer();
  StudioRenderer(const StudioRenderer&) = delete;
  StudioRenderer& operator=(const StudioRenderer&) = delete;

  const Room& room() const;
  const Rig& rig() const;
  const StudioLight& light() const;

  // The colour these cameras record for each vertex of the actor (lighting.h: the shader's light
  // and this renderer's shadow settings, evaluated on the CPU). Needs no GL: callable from any
  // thread, e.g. while the next frame renders.
  std::vector<Rgb> litActorColours(const PosedActor& actor) const;

  // The empty room from one camera (what a studio records before the performer walks in).
  Image renderBackground(size_t camera);
  // The actor in the room from every camera. `frame` seeds the noise. Masks only when asked.
  std::vector<CameraView> render(const PosedActor& actor, uint32_t frame, bool masks = false);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace mugen::studio
