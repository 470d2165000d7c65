#include "runtime/render/renderer.h"

#include <glm/gtc/type_ptr.hpp>

#include "core/error.h"
#include "core/gl/framebuffer.h"
#include "core/gl/gl.h"
#include "core/gl/mesh_buffer.h"
#include "core/gl/shader.h"

namespace mugen::runtime {

namespace {

const char* kSceneVs = R"(#version 410 core
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec3 a_color;
uniform mat4 u_clip_from_world;
uniform mat4 u_world_from_model;
uniform mat4 u_shadow;   // identity, or the planar projection onto the floor
out vec3 v_normal;
out vec3 v_color;
out vec3 v_world;
void main() {
  vec4 w = u_shadow * (u_world_from_model * vec4(a_position, 1.0));
  v_world = w.xyz / w.w;
  v_normal = mat3(u_world_from_model) * a_normal;
  v_color = a_color;
  gl_Position = u_clip_from_world * w;
}
)";

const char* kSceneFs = R"(#version 410 core
in vec3 v_normal;
in vec3 v_color;
in vec3 v_world;
uniform int u_kind;        // 0 avatar, 1 floor, 2 shadow
uniform vec3 u_light_dir;  // toward the light
uniform int u_relight;     // 0: captured colour as is
out vec4 o_color;
void main() {
  if (u_kind == 2) { o_color = vec4(0.0, 0.0, 0.0, 0.45); return; }
  if (u_kind == 1) {
    // A quiet checker so that depth and scale read on the floor.
    float c = mod(floor(v_world.x * 2.0) + floor(v_world.y * 2.0), 2.0);
    float fade = clamp(1.0 - length(v_world.xy) / 6.0, 0.0, 1.0);
    o_color = vec4(vec3(0.22 + 0.06 * c) * (0.4 + 0.6 * fade), 1.0);
    return;
  }
  if (u_relight == 0) { o_color = vec4(v_color, 1.0); return; }
  vec3 n = normalize(v_normal);
  float diffuse = max(dot(n, u_light_dir), 0.0);
  float fill = 0.5 + 0.5 * n.z;  // sky-ish hemisphere fill
  vec3 lit = v_color * (0.30 * fill + 0.75 * diffuse + 0.12);
  o_color = vec4(min(lit, vec3(1.0)), 1.0);
}
)";

// Composes the two eye images (and the cross-dissolve partner) into the output.
const char* kComposeFs = R"(#version 410 core
in vec2 v_uv;
uniform sampler2D u_a;      // eye image, content frame A
uniform sampler2D u_b;      // eye image, content frame B (the same as A when alpha is 0)
uniform float u_alpha;
out vec4 o_color;
void main() {
  o_color = mix(texture(u_a, v_uv), texture(u_b, v_uv), u_alpha);
}
)";

glm::mat4 toGlm(const Eigen::Isometry3d& m) {
  glm::mat4 g(1.0f);
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) g[c][r] = static_cast<float>(m.matrix()(r, c));
  return g;
}

Eigen::Matrix4f toEigen(const glm::mat4& g) {
  Eigen::Matrix4f m;
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) m(r, c) = g[c][r];
  return m;
}

// Projects onto the plane z = 0 along the light direction l (pointing toward the light).
glm::mat4 floorShadow(const glm::vec3& l) {
  glm::mat4 s(1.0f);
  // p' = p - l * (p.z / l.z), with z' = 0 raised by a hair to stay above the floor.
  s[2][0] = -l.x / l.z;
  s[2][1] = -l.y / l.z;
  s[2][2] = 0.0f;
  s[3][2] = 0.002f;
  return s;
}

}  // namespace

struct Renderer::Impl {
  RenderSettings settings;
  gl::ShaderProgram scene, compose;
  gl::GpuMesh mesh_a, mesh_b, floor;
  gl::FullscreenTriangle tri;
  gl::Framebuffer eye_a, eye_b;  // one eye, frames A and B
  gl::Framebuffer eyes[2];       // composed (dissolved) left and right
  gl::Framebuffer output;
  const Mesh* uploaded_a = nullptr;
  const Mesh* uploaded_b = nullptr;
  glm::vec3 light_dir = glm::normalize(glm::vec3(0.35f, -0.45f, 1.0f));

  void drawScene(const EyeView& view, const gl::GpuMesh& mesh, const Eigen::Isometry3d& wfc,
                 const gl::Framebuffer& target) {
    target.bind();
    glEnable(GL_DEPTH_TEST);
    glClearColor(settings.background.x(), settings.background.y(), settings.background.z(), 1);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    const glm::mat4 clip_from_world = glm::mat4(view.projection * view.view);
    scene.use();
    scene.set("u_clip_from_world", toEigen(clip_from_world));
    scene.set("u_light_dir", Eigen::Vector3f(light_dir.x, light_dir.y, light_dir.z));
    const Eigen::Matrix4f model = toEigen(toGlm(wfc));
    if (settings.floor) {
      scene.set("u_world_from_model", Eigen::Matrix4f(Eigen::Matrix4f::Identity()));
      scene.set("u_shadow", Eigen::Matrix4f(Eigen::Matrix4f::Identity()));
      scene.set("u_kind", 1);
      floor.draw();
      // The shadow lies in one plane just above the floor: with depth writes on and GL_LESS,
      // the first shadow fragment at a pixel wins and overlapping triangles do not darken it
      // twice (no stencil buffer needed).
      glDepthFunc(GL_LESS);
      glEnable(GL_BLEND);
      glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
      scene.set("u_world_from_model", model);
      scene.set("u_shadow", toEigen(floorShadow(light_dir)));
      scene.set("u_kind", 2);
      mesh.draw();
      glDisable(GL_BLEND);
    }
    scene.set("u_world_from_model", model);
    scene.set("u_shadow", Eigen::Matrix4f(Eigen::Matrix4f::Identity()));
    scene.set("u_kind", 0);
    scene.set("u_relight", settings.relight ? 1 : 0);
    mesh.draw();
    gl::checkError("runtime scene");
  }
};

Renderer::Renderer(const RenderSettings& settings) : impl_(std::make_unique<Impl>()) {
  impl_->settings = settings;
  settings.screen.validate("runtime screen");
  impl_->scene = gl::ShaderProgram("runtime.scene", {kSceneVs, kSceneFs, ""});
  impl_->compose =
      gl::ShaderProgram("runtime.compose", {gl::FullscreenTriangle::vertexShader(), kComposeFs, ""});
  gl::FramebufferSpec spec;
  spec.width = settings.eye_width;
  spec.height = settings.eye_height;
  spec.depth = gl::DepthAttachment::kRenderbuffer;
  impl_->eye_a = gl::Framebuffer(spec);
  impl_->eye_b = gl::Framebuffer(spec);
  impl_->eyes[0] = gl::Framebuffer(spec);
  impl_->eyes[1] = gl::Framebuffer(spec);
  gl::FramebufferSpec out = spec;
  out.width = outputWidth();
  out.height = outputHeight();
  out.depth = gl::DepthAttachment::kNone;
  impl_->output = gl::Framebuffer(out);

  Mesh floor;
  const float r = 8.0f;
  floor.positions = {{-r, -r, 0}, {r, -r, 0}, {r, r, 0}, {-r, r, 0}};
  floor.normals.assign(4, Eigen::Vector3f(0, 0, 1));
  floor.colors.assign(4, Rgb{128, 128, 128});
  floor.triangles = {{0, 1, 2}, {0, 2, 3}};
  impl_->floor.upload(floor);
}

Renderer::~Renderer() = default;

int Renderer::outputWidth() const {
  return impl_->settings.mode == StereoMode::kSideBySide ? 2 * impl_->settings.eye_width
                                                         : impl_->settings.eye_width;
}
int Renderer::outputHeight() const {
  return impl_->settings.mode == StereoMode::kTopBottom ? 2 * impl_->settings.eye_height
                                                        : impl_->settings.eye_height;
}

void Renderer::render(const AvatarDraw& a, const AvatarDraw* b, double alpha, const HeadPose& head,
                      double eye_separation) {
  Impl& m = *impl_;
  MUGEN_CHECK(a.mesh != nullptr, "renderer", "no mesh to draw");
  if (m.uploaded_a != a.mesh) {
    m.mesh_a.upload(*a.mesh);
    m.uploaded_a = a.mesh;
  }
  const bool dissolve = b && b->mesh && alpha > 1e-6;
  if (dissolve && m.uploaded_b != b->mesh) {
    m.mesh_b.upload(*b->mesh);
    m.uploaded_b = b->mesh;
  }
  const StereoMode mode = m.settings.mode;
  const int neyes = mode == StereoMode::kMono ? 1 : 2;
  for (int e = 0; e < neyes; ++e) {
    const int which = neyes == 1 ? 0 : (e == 0 ? -1 : +1);
    const EyeView view = offAxisView(m.settings.screen,
                                     eyePosition(head, m.settings.screen, eye_separation, which),
                                     m.settings.near_m, m.settings.far_m);
    m.drawScene(view, m.mesh_a, a.world_from_content, m.eye_a);
    if (dissolve) m.drawScene(view, m.mesh_b, b->world_from_content, m.eye_b);
    // Dissolve into this eye's image.
    m.eyes[e].bind();
    glDisable(GL_DEPTH_TEST);
    m.compose.use();
    m.eye_a.color(0).bind(0);
    (dissolve ? m.eye_b : m.eye_a).color(0).bind(1);
    m.compose.set("u_a", 0);
    m.compose.set("u_b", 1);
    m.compose.set("u_alpha", dissolve ? static_cast<float>(alpha) : 0.0f);
    m.tri.draw();
  }

  // Compose the eyes into the output.
  m.output.bind();
  glDisable(GL_DEPTH_TEST);
  glClearColor(0, 0, 0, 1);
  glClear(GL_COLOR_BUFFER_BIT);
  m.compose.use();
  m.compose.set("u_alpha", 0.0f);
  const int w = m.settings.eye_width, h = m.settings.eye_height;
  auto drawEye = [&](int e, int x, int y) {
    glViewport(x, y, w, h);
    m.eyes[e].color(0).bind(0);
    m.eyes[e].color(0).bind(1);
    m.compose.set("u_a", 0);
    m.compose.set("u_b", 1);
    m.tri.draw();
  };
  switch (mode) {
    case StereoMode::kMono: drawEye(0, 0, 0); break;
    case StereoMode::kSideBySide:
      drawEye(0, 0, 0);
      drawEye(1, w, 0);
      break;
    case StereoMode::kTopBottom:  // left eye on top (GL's y goes up)
      drawEye(0, 0, h);
      drawEye(1, 0, 0);
      break;
    case StereoMode::kAnaglyph:  // red from the left eye, green and blue from the right
      glColorMask(GL_TRUE, GL_FALSE, GL_FALSE, GL_TRUE);
      drawEye(0, 0, 0);
      glColorMask(GL_FALSE, GL_TRUE, GL_TRUE, GL_TRUE);
      drawEye(1, 0, 0);
      glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
      break;
    case StereoMode::kQuadBuffer:
      // Offscreen there is no left/right back buffer: side by side in the output, and the
      // windowed path presents each half to GL_BACK_LEFT / GL_BACK_RIGHT.
      drawEye(0, 0, 0);
      break;
  }
  gl::checkError("runtime compose");
}

Image Renderer::readOutput() const { return impl_->output.readRgb8(0); }

void Renderer::presentTo(int width, int height) const {
  const Impl& m = *impl_;
  gl::Framebuffer::bindDefault(width, height);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
  glDisable(GL_DEPTH_TEST);
  m.compose.use();
  m.output.color(0).bind(0);
  m.output.color(0).bind(1);
  m.compose.set("u_a", 0);
  m.compose.set("u_b", 1);
  m.compose.set("u_alpha", 0.0f);
  m.tri.draw();
}

}  // namespace mugen::runtime
