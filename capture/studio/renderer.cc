#include "capture/studio/renderer.h"

#include <cstdio>
#include <algorithm>
#include <cmath>
#include <map>

#include "capture/studio/lens.h"
#include "capture/studio/lighting.h"
#include "capture/studio/renderer_shaders.h"
#include "core/error.h"
#include "core/fileio.h"
#include "core/gl/context.h"
#include "core/gl/framebuffer.h"
#include "core/gl/gl.h"
#include "core/gl/mesh_buffer.h"
#include "core/gl/shader.h"
#include "core/gl/texture.h"

namespace mugen::studio {

namespace {

constexpr const char* kVersion = "#version 410 core\n";
constexpr double kNear = 0.05, kFar = 50.0;

// The lighting code's constants from lighting.h, written as GLSL constants for a program that
// takes `taps` shadow lookups per fragment (%.9g prints every float exactly).
std::string lightingConstants(int taps) {
  char buf[64];
  std::string s = "const int kShadowTaps = " + std::to_string(taps) + ";\n";
  std::snprintf(buf, sizeof buf, "const float kShadowOffset = %.9g;\n", kActorShadowOffsetM);
  s += buf;
  s += "const vec2 kPoisson[" + std::to_string(kPoissonTaps) + "] = vec2[](";
  for (int i = 0; i < kPoissonTaps; ++i) {
    std::snprintf(buf, sizeof buf, "%svec2(%.9g, %.9g)", i ? ", " : "", kPoisson[i].x(), kPoisson[i].y());
    s += buf;
  }
  return s + ");\n";
}
std::string withProjection(const char* body, int taps) {
  return std::string(kVersion) + shaders::kProjection + lightingConstants(taps) + shaders::kLighting + body;
}
std::string withLighting(const char* body, int taps) {
  return std::string(kVersion) + lightingConstants(taps) + shaders::kLighting + body;
}

Eigen::Matrix4f toMatrix4f(const Eigen::Isometry3d& t) { return t.matrix().cast<float>(); }

// The part of a material's texture that identifies it between frames: actors hand out a copy of
// their textures with every pose, and uploading (and mip-mapping) them again each frame would
// cost more than drawing.
uint32_t fingerprint(const Image& img) {
  uint32_t h = crc32(&img.width, sizeof img.width);
  h = crc32(&img.height, sizeof img.height, h);
  const size_t n = img.data.size();
  const size_t stride = std::max<size_t>(1, n / 8192);
  for (size_t i = 0; i < n; i += stride) h = crc32(&img.data[i], 1, h);
  return h;
}

}  // namespace

struct StudioRenderer::Impl {
  Rig rig;
  RenderOptions options;
  Room room;
  StudioLight light;
  std::unique_ptr<gl::EglOffscreenContext> context;
  std::vector<LensLimits> lenses;

  std::unique_ptr<gl::ShaderProgram> room_prog, actor_prog, shadow_prog, noise_prog,
      shadow_floor_prog;
  std::unique_ptr<gl::GpuMesh> shadow_floor;  // the floor under this frame's shadow
  std::vector<std::unique_ptr<gl::GpuMesh>> room_meshes;
  std::vector<gl::Texture2D> room_textures;
  std::unique_ptr<gl::GpuMesh> actor_mesh;
  std::map<uint32_t, gl::Texture2D> actor_textures;
  std::unique_ptr<gl::FullscreenTriangle> fullscreen;

  // Framebuffers by image size (cameras of one size share them).
  struct Targets {
    std::unique_ptr<gl::Framebuffer> ms, resolved, noisy;
  };
  std::map<std::pair<int, int>, Targets> targets;
  std::unique_ptr<gl::Framebuffer> shadow_fb;
  // The empty room per camera, rendered once: every frame starts from a copy of it (the room is
  // static; only the shadow and the actor change).
  std::vector<std::unique_ptr<gl::Framebuffer>> room_cache;
  Eigen::Matrix4f shadow_from_world = Eigen::Matrix4f::Identity();
  float pcf_radius = 0;
  bool shadows_on = false;

  Targets& targetsFor(int w, int h) {
    auto& t = targets[{w, h}];
    if (!t.resolved) {
      const std::vector<gl::TextureFormat> formats = {gl::TextureFormat::kRgba8,
                                                      gl::TextureFormat::kR8};
      if (options.samples > 1)
        t.ms = std::make_unique<gl::Framebuffer>(gl::FramebufferSpec{
            .width = w, .height = h, .colors = formats, .samples = options.samples});
      t.resolved = std::make_unique<gl::Framebuffer>(gl::FramebufferSpec{
          .width = w, .height = h, .colors = formats,
          .depth = options.samples > 1 ? gl::DepthAttachment::kNone
                                       : gl::DepthAttachment::kRenderbuffer,
          .color_options = {.linear = false}});
      if (options.noise_sigma > 0)
        t.noisy = std::make_unique<gl::Framebuffer>(gl::FramebufferSpec{
            .width = w, .height = h, .depth = gl::DepthAttachment::kNone});
    }
    return t;
  }

  void setLightingUniforms(const gl::ShaderProgram& p) const {
    p.set("u_key_dir", Eigen::Vector3f(light.key_dir.cast<float>()));
    p.set("u_key_color", light.key_color);
    p.set("u_sky_color", light.sky_color);
    p.set("u_ground_color", light.ground_color);
    p.set("u_fill_color", light.fill_color);
    for (int i = 0; i < 4; ++i)
      p.set("u_fill_pos[" + std::to_string(i) + "]", light.fill_pos[i]);
    p.set("u_shadows", shadows_on ? 1 : 0);
    p.set("u_shadow_map", 1);
    p.set("u_shadow_from_world", shadow_from_world);
    p.set("u_pcf_radius", pcf_radius);
  }

  void setCameraUniforms(const gl::ShaderProgram& p, size_t cam_index) const {
    const Camera& cam = rig.cameras[cam_index];
    const LensLimits& lens = lenses[cam_index];
    p.set("u_cam_from_world", toMatrix4f(cam.cam_from_world));
    p.set("u_fxfycxcy", Eigen::Vector4f(cam.fx, cam.fy, cam.cx, cam.cy));
    p.set("u_k1k2p1p2", Eigen::Vector4f(cam.distortion.k1, cam.distortion.k2, cam.distortion.p1,
                                        cam.distortion.p2));
    p.set("u_k3", static_cast<float>(cam.distortion.k3));
    p.set("u_image_size", Eigen::Vector2f(cam.width, cam.height));
    p.set("u_r_max", static_cast<float>(lens.r_max));
    p.set("u_scale_at_max", static_cast<float>(lens.scale_at_max));
    const double a = (kFar + kNear) / (kFar - kNear), b = -2 * kFar * kNear / (kFar - kNear);
    p.set("u_depth_ab", Eigen::Vector2f(a, b));
    p.set("u_camera_center", Eigen::Vector3f(cam.center().cast<float>()));
  }

  // Fits the shadow map's orthographic box around the actor as seen from the key light.
  void prepareShadow(const PosedActor& actor) {
    const ShadowProjection sp = fitShadow(light, actor.mesh, options.shadow_softness_m);
    shadow_from_world = sp.shadow_from_world.cast<float>();
    pcf_radius = static_cast<float>(sp.pcf_radius);
    const Eigen::Vector3d f = light.key_dir;
    const Eigen::Vector3d side = sp.light_from_world.row(0).transpose();
    const Eigen::Vector3d up = sp.light_from_world.row(1).transpose();
    const Eigen::Vector3d lo = sp.lo, hi = sp.hi;

    // Where the shadow map's box meets the floor, along the light: a parallelogram, clipped to
    // the room and tessellated for the lens distortion.
    Eigen::Vector3d corners[4];
    for (int k = 0; k < 4; ++k) {
      const double x = k & 1 ? hi.x() : lo.x(), y = k & 2 ? hi.y() : lo.y();
      const Eigen::Vector3d p0 = x * side + y * up;
      corners[k] = p0 - f * (p0.z() / f.z());
    }
    Eigen::AlignedBox2d floor_box;
    for (const auto& c : corners) floor_box.extend(c.head<2>());
    floor_box = floor_box.intersection(Eigen::AlignedBox2d(room.box.min().head<2>(),
                                                           room.box.max().head<2>()));
    Mesh patch;
    if (!floor_box.isEmpty()) {
      const Eigen::Vector2d size = floor_box.sizes();
      const int nx = std::max(1, static_cast<int>(std::ceil(size.x() / 0.1)));
      const int ny = std::max(1, static_cast<int>(std::ceil(size.y() / 0.1)));
      for (int j = 0; j <= ny; ++j)
        for (int i = 0; i <= nx; ++i) {
          const Eigen::Vector2d q = floor_box.min() + size.cwiseProduct(
                                                          Eigen::Vector2d(double(i) / nx, double(j) / ny));
          patch.positions.emplace_back(q.x(), q.y(), 0.0f);
          patch.normals.emplace_back(0.0f, 0.0f, 1.0f);
        }
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
          const uint32_t a = j * (nx + 1) + i, b = a + 1, c = a + nx + 2, d = a + nx + 1;
          patch.triangles.push_back({a, b, c});
          patch.triangles.push_back({a, c, d});
        }
    }
    shadow_floor->upload(patch);
  }

  void drawShadowOnFloor(size_t cam) {
    if (shadow_floor->triangleCount() == 0) return;
    shadow_floor_prog->use();
    setCameraUniforms(*shadow_floor_prog, cam);
    setLightingUniforms(*shadow_floor_prog);
    shadow_fb->depthTexture().bind(1);
    glEnable(GL_BLEND);
    glBlendFunc(GL_DST_COLOR, GL_ZERO);
    glColorMaski(1, GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);  // the mask stays background
    shadow_floor->draw();
    glColorMaski(1, GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    glDisable(GL_BLEND);
  }

  void drawRoom(size_t cam) {
    room_prog->use();
    setCameraUniforms(*room_prog, cam);
    setLightingUniforms(*room_prog);
    room_prog->set("u_albedo", 0);
    for (size_t s = 0; s < room_meshes.size(); ++s) {
      room_textures[s].bind(0);
      room_meshes[s]->draw();
    }
  }

  struct MaterialRange {
    size_t first = 0, count = 0;
    int material = -1;
  };
  std::vector<MaterialRange> actor_ranges;

  void uploadActor(const PosedActor& actor) {
    const Mesh& mesh = actor.mesh;
    std::vector<MaterialRange> ranges;
    const bool per_material = !actor.triangle_material.empty() && !actor.materials.empty();
    if (per_material) {
      MUGEN_CHECK(actor.triangle_material.size() == mesh.triangles.size(), "posed actor",
                  actor.triangle_material.size() << " triangle materials for "
                                                 << mesh.triangles.size() << " triangles");
      const int n_mat = static_cast<int>(actor.materials.size());
      std::vector<std::vector<uint32_t>> by_mat(n_mat + 1);
      for (size_t t = 0; t < mesh.triangles.size(); ++t) {
        const int m = actor.triangle_material[t];
        by_mat[m >= 0 && m < n_mat ? m : n_mat].push_back(static_cast<uint32_t>(t));
      }
      std::vector<Triangle> sorted;
      sorted.reserve(mesh.triangles.size());
      for (int m = 0; m <= n_mat; ++m) {
        if (by_mat[m].empty()) continue;
        ranges.push_back({sorted.size(), by_mat[m].size(), m < n_mat ? m : -1});
        for (uint32_t t : by_mat[m]) sorted.push_back(mesh.triangles[t]);
      }
      actor_mesh->uploadVertices(mesh, actor.uvs.empty() ? nullptr : &actor.uvs);
      actor_mesh->uploadTriangles(sorted);
    } else {
      actor_mesh->upload(mesh, actor.uvs.empty() ? nullptr : &actor.uvs);
      ranges.push_back({0, mesh.triangles.size(), -1});
    }
    actor_ranges = std::move(ranges);
  }

  // The texture for a material, uploaded once per distinct image.
  const gl::Texture2D* materialTexture(const ActorMaterial& m) {
    if (m.texture.empty()) return nullptr;
    const uint32_t key = fingerprint(m.texture);
    auto it = actor_textures.find(key);
    if (it == actor_textures.end())
      it = actor_textures
               .emplace(key, gl::Texture2D::fromImage(
                                 m.texture, {.mipmaps = true, .trilinear = false, .repeat = true}))
               .first;
    return &it->second;
  }

  void drawActor(const PosedActor& actor, size_t cam) {
    actor_prog->use();
    setCameraUniforms(*actor_prog, cam);
    setLightingUniforms(*actor_prog);
    actor_prog->set("u_albedo", 0);
    if (shadow_fb) shadow_fb->depthTexture().bind(1);
    for (const MaterialRange& r : actor_ranges) {
      // A material's texture already carries its colour factor (actor.h); without a texture
      // the vertex colours do.
      const gl::Texture2D* tex =
          r.material >= 0 ? materialTexture(actor.materials[r.material]) : nullptr;
      actor_prog->set("u_textured", tex ? 1 : 0);
      if (tex) tex->bind(0);
      actor_mesh->drawTriangles(r.first, r.count);
    }
  }

  CameraView finishView(size_t cam, uint32_t noise_seed, bool want_mask) {
    const Camera& c = rig.cameras[cam];
    Targets& t = targetsFor(c.width, c.height);
    if (t.ms) {
      t.ms->blitTo(*t.resolved, 0, 0);
      if (want_mask) t.ms->blitTo(*t.resolved, 1, 1);
    }
    CameraView view;
    if (t.noisy) {
      t.noisy->bind();
      glDisable(GL_DEPTH_TEST);
      noise_prog->use();
      t.resolved->color(0).bind(0);
      noise_prog->set("u_src", 0);
      noise_prog->set("u_sigma", static_cast<float>(options.noise_sigma / 255.0));
      glUniform1ui(noise_prog->location("u_seed"), noise_seed);
      fullscreen->draw();
      view.color = t.noisy->readRgb8(0, gl::RowOrder::kGl);
    } else {
      view.color = t.resolved->readRgb8(0, gl::RowOrder::kGl);
    }
    if (want_mask) {
      view.mask = t.resolved->readMono8(1, gl::RowOrder::kGl);
      // Coverage of at least half the samples counts as actor.
      for (uint8_t& v : view.mask.data) v = v >= 128 ? 255 : 0;
    }
    gl::checkError("camera " + c.name + " render");
    return view;
  }

  // The target of camera `cam` holding the empty room, its mask cleared, depth cleared.
  void beginView(size_t cam) {
    const Camera& c = rig.cameras[cam];
    Targets& t = targetsFor(c.width, c.height);
    gl::Framebuffer& target = t.ms ? *t.ms : *t.resolved;
    if (room_cache.size() != rig.cameras.size()) room_cache.resize(rig.cameras.size());
    if (!room_cache[cam]) {
      room_cache[cam] = std::make_unique<gl::Framebuffer>(gl::FramebufferSpec{
          .width = c.width, .height = c.height, .colors = {gl::TextureFormat::kRgba8},
          .depth = gl::DepthAttachment::kNone, .samples = options.samples});
      room_cache[cam]->bind();
      glClearColor(0, 0, 0, 0);
      glClear(GL_COLOR_BUFFER_BIT);
      // The room is a box seen from inside: no surface hides another, so no depth test.
      glDisable(GL_DEPTH_TEST);
      drawRoom(cam);
    }
    room_cache[cam]->copyTo(target, 0, 0);
    target.bind();
    const float zero[4] = {0, 0, 0, 0};
    glClearBufferfv(GL_COLOR, 1, zero);
    glClear(GL_DEPTH_BUFFER_BIT);
  }
};

StudioRenderer::StudioRenderer(const Rig& rig, const RenderOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  rig.validate("rig " + rig.name);
  MUGEN_CHECK(!rig.cameras.empty(), "rig " + rig.name, "has no cameras");
  MUGEN_CHECK(options.samples >= 1 && options.samples <= 16, "render options",
              "samples " << options.samples);
  MUGEN_CHECK(options.noise_sigma >= 0 && options.noise_sigma < 128, "render options",
              "noise sigma " << options.noise_sigma);
  s.rig = rig;
  s.options = options;
  for (const Camera& cam : rig.cameras) s.lenses.push_back(lensLimits(cam));
  s.room = roomAroundRig(rig);
  const Eigen::Vector3d lo = s.room.box.min(), hi = s.room.box.max();
  s.light = StudioLight::forRoom(s.room.box);

  s.context = std::make_unique<gl::EglOffscreenContext>();
  s.room_prog = std::make_unique<gl::ShaderProgram>(
      "studio.room", gl::ShaderSources{withProjection(shaders::kRoomVs, kFloorShadowTaps),
                                       withLighting(shaders::kRoomFs, kFloorShadowTaps)});
  // (the vertex stages carry the lighting code too: the room is lit per vertex)
  s.actor_prog = std::make_unique<gl::ShaderProgram>(
      "studio.actor", gl::ShaderSources{withProjection(shaders::kActorVs, kActorShadowTaps),
                                        withLighting(shaders::kActorFs, kActorShadowTaps)});
  s.shadow_prog = std::make_unique<gl::ShaderProgram>(
      "studio.shadow", gl::ShaderSources{std::string(kVersion) + shaders::kShadowVs,
                                         std::string(kVersion) + shaders::kShadowFs});
  s.noise_prog = std::make_unique<gl::ShaderProgram>(
      "studio.noise",
      gl::ShaderSources{gl::FullscreenTriangle::vertexShader(),
                        std::string(kVersion) + shaders::kNoiseFs});
  s.shadow_floor_prog = std::make_unique<gl::ShaderProgram>(
      "studio.shadow_floor", gl::ShaderSources{withProjection(shaders::kShadowFloorVs, kFloorShadowTaps),
                                               withLighting(shaders::kShadowFloorFs, kFloorShadowTaps)});
  s.shadow_floor = std::make_unique<gl::GpuMesh>();
  s.fullscreen = std::make_unique<gl::FullscreenTriangle>();

  for (const RoomSurface& surf : buildRoomSurfaces(s.room, 0.1)) {
    auto mesh = std::make_unique<gl::GpuMesh>();
    mesh->upload(surf.mesh, &surf.uvs);
    s.room_meshes.push_back(std::move(mesh));
    const int ts = options.texture_size;
    Image tex = surf.kind == Surface::kFloor  ? floorTexture(ts, options.seed)
                : surf.kind == Surface::kWalls ? wallTexture(ts, ts, hi.z() - lo.z(), options.seed)
                                               : ceilingTexture(ts / 2, options.seed);
    s.room_textures.push_back(gl::Texture2D::fromImage(
        tex, {.mipmaps = true, .trilinear = false, .repeat = true}));
  }
  s.actor_mesh = std::make_unique<gl::GpuMesh>();
  s.shadow_fb = std::make_unique<gl::Framebuffer>(gl::FramebufferSpec{
      .width = options.shadow_map_size,
      .height = options.shadow_map_size,
      .colors = {},
      .depth = gl::DepthAttachment::kTexture,
      .depth_options = {.linear = true, .depth_compare = true}});
  gl::checkError("studio renderer setup");
}

StudioRenderer::~StudioRenderer() {
  // GL objects go before the context.
  if (impl_ && impl_->context) {
    impl_->context->makeCurrent();
    Impl& s = *impl_;
    s.targets.clear();
    s.room_cache.clear();
    s.shadow_fb.reset();
    s.actor_textures.clear();
    s.actor_mesh.reset();
    s.shadow_floor.reset();
    s.shadow_floor_prog.reset();
    s.room_textures.clear();
    s.room_meshes.clear();
    s.fullscreen.reset();
    s.room_prog.reset();
    s.actor_prog.reset();
    s.shadow_prog.reset();
    s.noise_prog.reset();
  }
}

const Room& StudioRenderer::room() const { return impl_->room; }
const Rig& StudioRenderer::rig() const { return impl_->rig; }
const StudioLight& StudioRenderer::light() const { return impl_->light; }

std::vector<Rgb> StudioRenderer::litActorColours(const PosedActor& actor) const {
  return studio::litActorColours(actor.mesh, impl_->light,
                                 {.map_size = impl_->options.shadow_map_size,
                                  .softness_m = impl_->options.shadow_softness_m});
}

Image StudioRenderer::renderBackground(size_t camera) {
  Impl& s = *impl_;
  MUGEN_CHECK(camera < s.rig.cameras.size(), "studio renderer", "no camera " << camera);
  s.context->makeCurrent();
  s.shadows_on = false;
  s.beginView(camera);
  // Plates get their own noise: a real plate is another exposure, not the same sensor noise.
  return s.finishView(camera, 0x9e3779b9u ^ static_cast<uint32_t>(camera) ^ (s.options.seed << 8),
                      false)
      .color;
}

std::vector<CameraView> StudioRenderer::render(const PosedActor& actor, uint32_t frame,
                                               bool masks) {
  Impl& s = *impl_;
  s.context->makeCurrent();
  // GpuMesh::upload checks indices and attribute counts.
  s.uploadActor(actor);

  s.prepareShadow(actor);
  s.shadow_fb->bind();
  glClear(GL_DEPTH_BUFFER_BIT);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  s.shadow_prog->use();
  s.shadow_prog->set("u_shadow_from_world", s.shadow_from_world);
  s.actor_mesh->draw();
  s.shadows_on = true;

  std::vector<CameraView> views;
  views.reserve(s.rig.cameras.size());
  for (size_t c = 0; c < s.rig.cameras.size(); ++c) {
    s.beginView(c);
    // The room never hides the actor (feet a millimetre below the floor still show): the actor
    // is drawn over it with a depth buffer of its own.
    glDisable(GL_DEPTH_TEST);
    s.drawShadowOnFloor(c);
    glEnable(GL_DEPTH_TEST);
    s.drawActor(actor, c);
    glDisable(GL_DEPTH_TEST);
    const uint32_t seed = (frame * 2654435761u) ^ (static_cast<uint32_t>(c) * 40503u) ^
                          (s.options.seed * 0x85ebca6bu);
    views.push_back(s.finishView(c, seed, masks));
  }
  return views;
}

}  // namespace mugen::studio
