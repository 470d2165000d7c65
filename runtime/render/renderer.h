// The runtime's renderer: the avatar's reconstructed mesh with its vertex colours as the cameras
// captured them (optionally relit by a key light and a sky fill), life-size (metres to metres), on a floor with the avatar's shadow, seen through an
// off-axis stereo view per eye, composed into mono / side-by-side / top-bottom / anaglyph.
// Between two content frames it cross-dissolves (the meshes of consecutive frames do not share
// connectivity), so 30 fps content plays smoothly at 90 Hz. Needs a current GL 4.1+ context.
#pragma once

#include <Eigen/Geometry>
#include <memory>

#include "core/image.h"
#include "core/mesh.h"
#include "runtime/render/stereo.h"

namespace mugen::runtime {

struct AvatarDraw {
  const Mesh* mesh = nullptr;
  Eigen::Isometry3d world_from_content = Eigen::Isometry3d::Identity();
};

struct RenderSettings {
  int eye_width = 960, eye_height = 1080;
  StereoMode mode = StereoMode::kSideBySide;
  Screen screen;
  double near_m = 0.05, far_m = 50;
  Eigen::Vector3f background = {0.08f, 0.08f, 0.1f};
  bool floor = true;
  // false: vertex colours shown as captured (they already hold the studio's light and shade);
  // true: multiplied by a key light, a sky fill and ambient, for colours captured flat.
  bool relight = false;
};

class Renderer {
 public:
  explicit Renderer(const RenderSettings& settings);  // throws mugen::Error for quad-buffer offscreen
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Output size of the composed picture for the mode.
  int outputWidth() const;
  int outputHeight() const;

  // Draws `a` blended toward `b` by alpha (b may be null or alpha 0: only a) for the eyes of
  // `head`, into the renderer's output framebuffer. Returns nothing; read with readOutput() or
  // blit with presentTo().
  void render(const AvatarDraw& a, const AvatarDraw* b, double alpha, const HeadPose& head,
              double eye_separation);
  Image readOutput() const;  // RGB8, row 0 at the top
  // Copies the output to the default framebuffer of a window (size in pixels).
  void presentTo(int width, int height) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace mugen::runtime
