// GLSL sources of the studio renderer (GLSL 4.10 core). Only renderer.cc includes this.
#pragma once

namespace mugen::studio::shaders {

// Camera projection with OpenCV distortion per vertex; see lens.h for the continuation past
// r_max. Pixel (u, v) (OpenCV: centre of the top-left pixel at 0,0) goes to GL window
// (u + 0.5, v + 0.5): image rows are GL rows, so a kGl readback is already top-down.
inline const char* kProjection = R"(
uniform mat4 u_cam_from_world;
uniform vec4 u_fxfycxcy;
uniform vec4 u_k1k2p1p2;
uniform float u_k3;
uniform vec2 u_image_size;
uniform float u_r_max;
uniform float u_scale_at_max;
uniform vec2 u_depth_ab;  // z_clip = a * z + b

vec4 projectToClip(vec3 p_world) {
  vec3 p = (u_cam_from_world * vec4(p_world, 1.0)).xyz;
  float z = p.z;
  vec2 pix_h;  // (pixel + 0.5) * z
  if (z > 1e-6 && dot(p.xy, p.xy) < u_r_max * u_r_max * z * z) {
    vec2 n = p.xy / z;
    float r2 = dot(n, n);
    float k1 = u_k1k2p1p2.x, k2 = u_k1k2p1p2.y, p1 = u_k1k2p1p2.z, p2 = u_k1k2p1p2.w;
    float radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * u_k3));
    vec2 d = n * radial + vec2(2.0 * p1 * n.x * n.y + p2 * (r2 + 2.0 * n.x * n.x),
                               p1 * (r2 + 2.0 * n.y * n.y) + 2.0 * p2 * n.x * n.y);
    pix_h = (u_fxfycxcy.xy * d + u_fxfycxcy.zw + 0.5) * z;
  } else {
    pix_h = u_fxfycxcy.xy * u_scale_at_max * p.xy + (u_fxfycxcy.zw + 0.5) * z;
  }
  return vec4(2.0 * pix_h / u_image_size - z, u_depth_ab.x * z + u_depth_ab.y, z);
}
)";

inline const char* kLighting = R"(
uniform vec3 u_key_dir;     // from the light into the scene
uniform vec3 u_key_color;
uniform vec3 u_sky_color;
uniform vec3 u_ground_color;
uniform vec3 u_fill_pos[4];
uniform vec3 u_fill_color;
uniform int u_shadows;
uniform sampler2DShadow u_shadow_map;
uniform mat4 u_shadow_from_world;  // world -> [0,1]^3 of the shadow map
uniform float u_pcf_radius;        // in shadow-map uv units
// The light's constants come from one C++ definition (lighting.h), which the ground truth's lit
// colours evaluate too: the lamps above as uniforms; the Poisson taps (kPoisson), how many this
// program takes (kShadowTaps) and the lookup's offset (kShadowOffset) as constants the renderer
// writes into the source, so that llvmpipe unrolls the loop (as uniforms they cost ~40 % more
// time per recorded frame).

// Percentage-closer filtering over kShadowTaps points of a Poisson disk, each a bilinear 2x2
// comparison: a soft shadow edge about 2 * u_pcf_radius wide.
float keyVisibility(vec3 p_world) {
  if (u_shadows == 0) return 1.0;
  vec3 c = (u_shadow_from_world * vec4(p_world, 1.0)).xyz;
  float ref = min(c.z, 1.0);
  float lit = 0.0;
  for (int i = 0; i < kShadowTaps; ++i)
    lit += texture(u_shadow_map, vec3(c.xy + kPoisson[i] * u_pcf_radius, ref));
  return lit / float(kShadowTaps);
}

vec3 shade(vec3 albedo, vec3 p, vec3 n, float visibility) {
  vec3 c = albedo * mix(u_ground_color, u_sky_color, n.z * 0.5 + 0.5);
  c += albedo * u_key_color * max(dot(n, -u_key_dir), 0.0) * visibility;
  for (int i = 0; i < 4; ++i) {
    vec3 l = u_fill_pos[i] - p;
    float d2 = dot(l, l);
    c += albedo * u_fill_color * max(dot(n, l * inversesqrt(d2)), 0.0) / (1.0 + d2);
  }
  return c;
}

vec3 toLinear(vec3 srgb) { return pow(srgb, vec3(2.2)); }
vec3 toDisplay(vec3 lin) { return pow(clamp(lin, 0.0, 1.0), vec3(1.0 / 2.2)); }
)";

// The room is static: its light is computed per vertex (the tessellation is 10 cm, light varies
// slowly) in display space, so that the fragment shader only fetches the texture. The key
// light's shadow is a second, multiplicative pass over the floor under the actor (kShadowFloor*):
// llvmpipe runs both sides of a branch, so a shadow lookup in this shader would cost every pixel
// of the room twelve shadow-map taps.
inline const char* kRoomVs = R"(
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 3) in vec2 a_uv;
out vec2 v_uv;
out vec3 v_lit;  // display-space light factor
void main() {
  v_uv = a_uv;
  v_lit = pow(shade(vec3(1.0), a_position, a_normal, 1.0), vec3(1.0 / 2.2));
  gl_Position = projectToClip(a_position);
}
)";

inline const char* kRoomFs = R"(
in vec2 v_uv;
in vec3 v_lit;
uniform sampler2D u_albedo;
layout(location = 0) out vec4 o_color;
layout(location = 1) out float o_mask;
void main() {
  // albedo_srgb * E^(1/2.2) == (albedo_linear * E)^(1/2.2): lighting in linear light without
  // a pow per fragment.
  o_color = vec4(clamp(texture(u_albedo, v_uv).rgb * v_lit, 0.0, 1.0), 1.0);
  o_mask = 0.0;
}
)";

// The floor patch under the actor's shadow, blended multiplicatively (dst * src): where the key
// light is blocked, the lit floor's colour becomes the unlit one.
inline const char* kShadowFloorVs = R"(
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
out vec3 v_world;
out vec3 v_ratio;  // unlit / lit, display space
void main() {
  v_world = a_position;
  vec3 lit = pow(shade(vec3(1.0), a_position, a_normal, 1.0), vec3(1.0 / 2.2));
  vec3 unlit = pow(shade(vec3(1.0), a_position, a_normal, 0.0), vec3(1.0 / 2.2));
  v_ratio = unlit / max(lit, vec3(1e-4));
  gl_Position = projectToClip(a_position);
}
)";

inline const char* kShadowFloorFs = R"(
in vec3 v_world;
in vec3 v_ratio;
layout(location = 0) out vec4 o_color;
void main() {
  o_color = vec4(mix(v_ratio, vec3(1.0), keyVisibility(v_world)), 1.0);
}
)";

// The actor, lit per vertex in display space like the room (albedo_srgb * E^(1/2.2)), with the
// key light's visibility filtered per fragment. Lit from the side the camera sees: assets have
// open and inward-facing sheets.
inline const char* kActorVs = R"(
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec3 a_color;
layout(location = 3) in vec2 a_uv;
uniform vec3 u_camera_center;
out vec3 v_shadow_pos;
out vec3 v_color;
out vec2 v_uv;
out vec3 v_lit;
out vec3 v_unlit;
void main() {
  vec3 n = a_normal;
  float len = length(n);
  n = len > 1e-8 ? n / len : vec3(0.0, 0.0, 1.0);
  if (dot(n, u_camera_center - a_position) < 0.0) n = -n;
  v_shadow_pos = a_position + n * kShadowOffset;
  v_color = a_color;
  v_uv = a_uv;
  v_lit = pow(shade(vec3(1.0), a_position, n, 1.0), vec3(1.0 / 2.2));
  v_unlit = pow(shade(vec3(1.0), a_position, n, 0.0), vec3(1.0 / 2.2));
  gl_Position = projectToClip(a_position);
}
)";

inline const char* kActorFs = R"(
in vec3 v_shadow_pos;
in vec3 v_color;
in vec2 v_uv;
in vec3 v_lit;
in vec3 v_unlit;
uniform int u_textured;
uniform sampler2D u_albedo;
layout(location = 0) out vec4 o_color;
layout(location = 1) out float o_mask;
void main() {
  vec3 albedo = u_textured != 0 ? texture(u_albedo, v_uv).rgb : v_color;
  vec3 light = mix(v_unlit, v_lit, keyVisibility(v_shadow_pos));
  o_color = vec4(clamp(albedo * light, 0.0, 1.0), 1.0);
  o_mask = 1.0;
}
)";

inline const char* kShadowVs = R"(
layout(location = 0) in vec3 a_position;
uniform mat4 u_shadow_from_world;
void main() {
  vec3 c = (u_shadow_from_world * vec4(a_position, 1.0)).xyz;
  gl_Position = vec4(c * 2.0 - 1.0, 1.0);
}
)";

inline const char* kShadowFs = R"(
void main() {}
)";

// Adds Gaussian noise (Box-Muller on an integer hash of pixel, frame and camera).
inline const char* kNoiseFs = R"(
in vec2 v_uv;
uniform sampler2D u_src;
uniform float u_sigma;  // in [0,1] units
uniform uint u_seed;
layout(location = 0) out vec4 o_color;
uint hash(uint x) {
  x ^= x >> 16; x *= 0x7feb352du; x ^= x >> 15; x *= 0x846ca68bu; x ^= x >> 16;
  return x;
}
float unit(uint h) { return (float(h >> 8) + 0.5) / 16777216.0; }
void main() {
  ivec2 ip = ivec2(gl_FragCoord.xy);
  vec3 c = texelFetch(u_src, ip, 0).rgb;
  uint h = hash(uint(ip.x) * 73856093u ^ uint(ip.y) * 19349663u ^ hash(u_seed));
  vec3 n;
  for (int i = 0; i < 3; ++i) {
    uint h1 = hash(h + uint(2 * i));
    uint h2 = hash(h + uint(2 * i + 1));
    n[i] = sqrt(-2.0 * log(unit(h1))) * cos(6.2831853 * unit(h2));
  }
  o_color = vec4(c + n * u_sigma, 1.0);
}
)";

}  // namespace mugen::studio::shaders
