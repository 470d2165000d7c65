// The EGL surfaceless context, framebuffers with readback, shaders and mesh upload, checked by
// rendering known geometry and reading the pixels back.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <memory>

#include "core/error.h"
#include "core/gl/context.h"
#include "core/gl/framebuffer.h"
#include "core/gl/gl.h"
#include "core/gl/mesh_buffer.h"
#include "core/gl/shader.h"
#include "core/gl/texture.h"

namespace mugen::gl {
namespace {

class GlOffscreen : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { ctx_ = std::make_unique<EglOffscreenContext>(); }
  static void TearDownTestSuite() { ctx_.reset(); }
  void SetUp() override { ctx_->makeCurrent(); }
  static std::unique_ptr<EglOffscreenContext> ctx_;
};
std::unique_ptr<EglOffscreenContext> GlOffscreen::ctx_;

const char* kFlatVs = R"(#version 410 core
layout(location = 0) in vec3 a_position;
layout(location = 2) in vec3 a_color;
layout(location = 3) in vec2 a_uv;
out vec3 v_color;
out vec2 v_uv;
void main() { v_color = a_color; v_uv = a_uv; gl_Position = vec4(a_position, 1.0); }
)";
const char* kFlatFs = R"(#version 410 core
in vec3 v_color;
layout(location = 0) out vec4 o_color;
void main() { o_color = vec4(v_color, 1.0); }
)";
const char* kTexFs = R"(#version 410 core
in vec2 v_uv;
uniform sampler2D u_tex;
layout(location = 0) out vec4 o_color;
void main() { o_color = texture(u_tex, v_uv); }
)";

std::array<uint8_t, 3> px(const Image& img, int x, int y) {
  const uint8_t* p = &img.data[(static_cast<size_t>(y) * img.width + x) * 3];
  return {p[0], p[1], p[2]};
}

TEST_F(GlOffscreen, GivesACoreContextOfAtLeast41) {
  const ContextInfo info = ctx_->info();
  EXPECT_GE(info.major * 10 + info.minor, 41) << info.version;
  EXPECT_FALSE(info.renderer.empty());
  GLint profile = 0;
  glGetIntegerv(GL_CONTEXT_PROFILE_MASK, &profile);
  EXPECT_TRUE(profile & GL_CONTEXT_CORE_PROFILE_BIT) << "not a core profile: " << info.version;
}

// A red triangle over the lower-left half of NDC (y up in GL): in image rows (top-down) it
// fills the bottom-left corner; everything else keeps the clear colour.
TEST_F(GlOffscreen, TriangleReadsBackWhereItWasDrawn) {
  Framebuffer fb({.width = 64, .height = 48});
  Mesh tri;
  tri.positions = {{-1, -1, 0}, {1, -1, 0}, {-1, 1, 0}};
  tri.colors = {{255, 0, 0}, {255, 0, 0}, {255, 0, 0}};
  tri.triangles = {{0, 1, 2}};
  GpuMesh gpu;
  gpu.upload(tri);
  ShaderProgram prog("test.flat", {kFlatVs, kFlatFs});
  fb.bind();
  glClearColor(0, 0, 1, 1);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  prog.use();
  gpu.draw();
  checkError("draw");
  const Image img = fb.readRgb8();
  ASSERT_EQ(img.width, 64);
  ASSERT_EQ(img.height, 48);
  // Bottom-left pixel (image row 47) is red; top-right is blue.
  EXPECT_EQ(px(img, 0, 47), (std::array<uint8_t, 3>{255, 0, 0}));
  EXPECT_EQ(px(img, 63, 0), (std::array<uint8_t, 3>{0, 0, 255}));
  // Count: the diagonal x/64 + y'/48 < 1 (y' from the bottom), pixel centres: half the area.
  int red = 0;
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 64; ++x) {
      const auto c = px(img, x, y);
      const bool inside = (x + 0.5) / 64.0 + (47 - y + 0.5) / 48.0 < 1.0;
      if (c[0] == 255) {
        ++red;
      }
      // Pixels whose centre is clearly on one side must have that colour.
      const double margin = std::abs((x + 0.5) / 64.0 + (47 - y + 0.5) / 48.0 - 1.0);
      if (margin > 0.03) {
        EXPECT_EQ(c[0] == 255, inside) << "pixel " << x << "," << y;
      }
    }
  EXPECT_NEAR(red, 64 * 48 / 2, 64);
  // Row order kGl gives GL's bottom-up rows.
  const Image gl_rows = fb.readRgb8(0, RowOrder::kGl);
  EXPECT_EQ(px(gl_rows, 0, 0), (std::array<uint8_t, 3>{255, 0, 0}));
}

// Draws `what` with prog into the bound framebuffer fb, texture t on unit 0 as `sampler`; fb's
// picture.
template <typename Drawable>
Image drawSampling(const Framebuffer& fb, const ShaderProgram& prog, const Texture2D& t, const char* sampler,
                   const Drawable& what) {
  prog.use();
  t.bind(0);
  prog.set(sampler, 0);
  what.draw();
  return fb.readRgb8();
}

// A full-viewport quad sampling a 2x2 nearest-filtered texture: each quadrant gets one texel,
// with image row 0 of the texture at the top of the picture when uv.y runs downwards.
TEST_F(GlOffscreen, TexturedQuadSamplesTheTexture) {
  Image tex;
  tex.width = 2;
  tex.height = 2;
  tex.data = {255, 0, 0, 0, 255, 0,  // top row: red, green
              0, 0, 255, 255, 255, 255};  // bottom row: blue, white
  Texture2D t = Texture2D::fromImage(tex, {.linear = false});
  Mesh quad;
  quad.positions = {{-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}};
  quad.triangles = {{0, 1, 2}, {0, 2, 3}};
  // Texture row 0 sits at t = 0; put it at the top (NDC y = +1).
  std::vector<Eigen::Vector2f> uvs = {{0, 1}, {1, 1}, {1, 0}, {0, 0}};
  GpuMesh gpu;
  gpu.upload(quad, &uvs);
  ShaderProgram prog("test.tex", {kFlatVs, kTexFs});
  Framebuffer fb({.width = 32, .height = 32, .depth = DepthAttachment::kNone});
  fb.bind();
  glClear(GL_COLOR_BUFFER_BIT);
  const Image img = drawSampling(fb, prog, t, "u_tex", gpu);
  EXPECT_EQ(px(img, 4, 4), (std::array<uint8_t, 3>{255, 0, 0}));
  EXPECT_EQ(px(img, 27, 4), (std::array<uint8_t, 3>{0, 255, 0}));
  EXPECT_EQ(px(img, 4, 27), (std::array<uint8_t, 3>{0, 0, 255}));
  EXPECT_EQ(px(img, 27, 27), (std::array<uint8_t, 3>{255, 255, 255}));
}

TEST_F(GlOffscreen, DepthTestKeepsTheNearerTriangleAndDepthReadsBack) {
  Mesh m;
  // Far green quad at z = 0.5, near red triangle at z = -0.5 over the left half.
  m.positions = {{-1, -1, 0.5f}, {1, -1, 0.5f}, {1, 1, 0.5f}, {-1, 1, 0.5f},
                 {-1, -1, -0.5f}, {0, -1, -0.5f}, {-1, 1, -0.5f}};
  m.colors = {{0, 255, 0}, {0, 255, 0}, {0, 255, 0}, {0, 255, 0},
              {255, 0, 0}, {255, 0, 0}, {255, 0, 0}};
  m.triangles = {{4, 5, 6}, {0, 1, 2}, {0, 2, 3}};  // near one first
  GpuMesh gpu;
  gpu.upload(m);
  ShaderProgram prog("test.flat", {kFlatVs, kFlatFs});
  Framebuffer fb({.width = 16, .height = 16});
  fb.bind();
  glEnable(GL_DEPTH_TEST);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  prog.use();
  gpu.draw();
  glDisable(GL_DEPTH_TEST);
  const Image img = fb.readRgb8();
  EXPECT_EQ(px(img, 1, 14)[0], 255);  // bottom-left: the near red triangle
  EXPECT_EQ(px(img, 14, 1)[1], 255);  // top-right: green behind nothing
  const std::vector<float> depth = fb.readDepth();
  EXPECT_NEAR(depth[14 * 16 + 1], 0.25f, 1e-3);  // z_ndc -0.5 -> window depth 0.25
  EXPECT_NEAR(depth[1 * 16 + 14], 0.75f, 1e-3);
}

TEST_F(GlOffscreen, MultipleRenderTargetsAndMonoReadback) {
  const char* fs = R"(#version 410 core
layout(location = 0) out vec4 o_color;
layout(location = 1) out float o_mask;
void main() { o_color = vec4(0.2, 0.4, 0.6, 1.0); o_mask = 1.0; }
)";
  ShaderProgram prog("test.mrt", {FullscreenTriangle::vertexShader(), fs});
  Framebuffer fb({.width = 8, .height = 8,
                  .colors = {TextureFormat::kRgba8, TextureFormat::kR8},
                  .depth = DepthAttachment::kNone});
  FullscreenTriangle full;
  fb.bind();
  glClear(GL_COLOR_BUFFER_BIT);
  prog.use();
  full.draw();
  const Image color = fb.readRgb8(0);
  const Image mask = fb.readMono8(1);
  EXPECT_NEAR(color.data[0], 51, 1);
  EXPECT_NEAR(color.data[1], 102, 1);
  EXPECT_NEAR(color.data[2], 153, 1);
  for (uint8_t v : mask.data) ASSERT_EQ(v, 255);
  EXPECT_THROW(fb.readRgb8(2), Error);
}

TEST_F(GlOffscreen, ShaderErrorsNameTheProgramStageAndLine) {
  const std::string bad_fs =
      "#version 410 core\nout vec4 o;\nvoid main() {\n  o = vec4(undeclared_thing);\n}\n";
  try {
    ShaderProgram prog("test.broken", {kFlatVs, bad_fs});
    FAIL() << "compiled a broken shader";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("test.broken"), std::string::npos) << what;
    EXPECT_NE(what.find("fragment"), std::string::npos) << what;
    EXPECT_NE(what.find("undeclared_thing"), std::string::npos) << what;
    EXPECT_NE(what.find("line 4"), std::string::npos) << what;
  }
  // Link errors: the fragment shader calls a function no stage defines.
  const std::string link_fs =
      "#version 410 core\nout vec4 o;\nvec4 nowhere();\nvoid main() { o = nowhere(); }\n";
  const std::string link_vs = "#version 410 core\nvoid main() { gl_Position = vec4(0); }\n";
  try {
    ShaderProgram prog("test.unlinked", {link_vs, link_fs});
    FAIL() << "linked mismatched stages";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("test.unlinked"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("link"), std::string::npos) << e.what();
  }
}

TEST_F(GlOffscreen, BadInputIsRejectedWithAReason) {
  EXPECT_THROW(Framebuffer({.width = 0, .height = 10}), Error);
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m.triangles = {{0, 1, 3}};
  GpuMesh gpu;
  try {
    gpu.upload(m);
    FAIL() << "uploaded an out-of-range index";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("triangle 0 uses vertex 3"), std::string::npos)
        << e.what();
  }
  m.triangles = {{0, 1, 2}};
  m.colors = {{1, 2, 3}};
  EXPECT_THROW(gpu.upload(m), Error);
  Image bad;
  bad.width = 4;
  bad.height = 4;
  bad.data.resize(5);
  EXPECT_THROW(Texture2D::fromImage(bad), Error);
  EXPECT_THROW(Texture2D::fromFloats(2, 2, TextureFormat::kRg32f, std::vector<float>(3)), Error);
}

TEST_F(GlOffscreen, FloatTextureHoldsExactValues) {
  // A remap-style lookup: RG32F values must come back bit-exact through a nearest fetch.
  std::vector<float> data = {0.125f, 1000.5f, -3.25f, 7.0f};
  Texture2D t = Texture2D::fromFloats(2, 1, TextureFormat::kRg32f, data, {.linear = false});
  const char* fs = R"(#version 410 core
uniform sampler2D u_lut;
layout(location = 0) out vec4 o;
void main() {
  vec2 a = texelFetch(u_lut, ivec2(0, 0), 0).rg;
  vec2 b = texelFetch(u_lut, ivec2(1, 0), 0).rg;
  bool ok = a == vec2(0.125, 1000.5) && b == vec2(-3.25, 7.0);
  o = ok ? vec4(0, 1, 0, 1) : vec4(1, 0, 0, 1);
}
)";
  ShaderProgram prog("test.lut", {FullscreenTriangle::vertexShader(), fs});
  Framebuffer fb({.width = 2, .height = 2, .depth = DepthAttachment::kNone});
  FullscreenTriangle full;
  fb.bind();
  const Image img = drawSampling(fb, prog, t, "u_lut", full);
  EXPECT_EQ(px(img, 0, 0), (std::array<uint8_t, 3>{0, 255, 0}));
}

}  // namespace
}  // namespace mugen::gl

namespace mugen::gl {
namespace {

// A multisampled target resolves into a single-sampled one: a half-covered pixel column along a
// vertical edge through pixel centres reads back as the average of the two colours.
TEST_F(GlOffscreen, MultisampleResolvesEdgesToCoverage) {
  const char* fs = R"(#version 410 core
layout(location = 0) out vec4 o_color;
layout(location = 1) out float o_mask;
void main() { o_color = vec4(1.0); o_mask = 1.0; }
)";
  ShaderProgram prog("test.msaa", {kFlatVs, fs});
  Mesh m;  // the left half of the viewport, edge at x = 0 (NDC) = between pixel columns 7 and 8
  // of 16, moved half a pixel right so that it crosses column 8's centre.
  const float e = 1.0f / 16.0f;
  m.positions = {{-1, -1, 0}, {e, -1, 0}, {e, 1, 0}, {-1, 1, 0}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  GpuMesh gpu;
  gpu.upload(m);
  const std::vector<TextureFormat> formats = {TextureFormat::kRgba8, TextureFormat::kR8};
  Framebuffer ms({.width = 16, .height = 4, .colors = formats, .samples = 4});
  Framebuffer single({.width = 16, .height = 4, .colors = formats});
  ms.bind();
  glClearColor(0, 0, 0, 1);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  prog.use();
  gpu.draw();
  EXPECT_THROW(ms.readRgb8(), Error);
  ms.blitTo(single, 0, 0);
  ms.blitTo(single, 1, 1);
  const Image c = single.readRgb8();
  const Image mask = single.readMono8(1);
  EXPECT_EQ(c.data[3 * 2], 255);        // column 2: fully covered
  EXPECT_EQ(c.data[3 * 12], 0);         // column 12: empty
  EXPECT_GT(c.data[3 * 8], 40);         // column 8: partly covered
  EXPECT_LT(c.data[3 * 8], 215);
  EXPECT_EQ(mask.data[2], 255);
  EXPECT_EQ(mask.data[12], 0);
  EXPECT_GT(mask.data[8], 40);
  EXPECT_LT(mask.data[8], 215);
}

}  // namespace
}  // namespace mugen::gl
