// An actor of the virtual studio: something with named motions that can be posed at a time and
// gives its skinned, world-space surface and joints. Implemented by glTF assets (gltf_actor) and
// by the built-in procedural humanoid (builtin_actor).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/mesh.h"

namespace mugen::studio {

struct MotionInfo {
  std::string name;
  double duration_s = 0;  // 0 for a single-key pose
};

struct JointInfo {
  std::string name;
  int parent = -1;  // index into the joint list, -1 for a root
};

// One material of a posed actor: triangles with this material are drawn with `texture` sampled
// at the vertices' uvs when the texture is non-empty, else with the vertex colours.
struct ActorMaterial {
  Image texture;  // RGB8 base-colour texture, or empty
  Rgb base_color = {200, 200, 200};
};

// The actor at one instant, in the studio's world frame (metres, +Z up, floor at z = 0).
struct PosedActor {
  Mesh mesh;  // world-space positions, normals, per-vertex colours (texture sampled at the uvs)
  // One per vertex, or empty. glTF's convention: u to the right, v downwards, (0, 0) the top-left
  // corner of the texture's first row (Image rows are stored top first); wrap by repeating.
  std::vector<Eigen::Vector2f> uvs;
  std::vector<int> triangle_material;          // one per triangle (index into materials), or empty
  std::vector<ActorMaterial> materials;        // may be empty
  std::vector<JointInfo> joints;               // names and parents
  std::vector<Eigen::Vector3d> joint_positions;  // world-space, one per joint
};

// Where the actor stands and how big it is.
struct ActorPlacement {
  double height_m = 0;  // scale so that the standing (rest or first-frame) height is this; 0: keep
  double x = 0, y = 0;  // metres on the floor
  double yaw_deg = 0;   // about +Z
};

class Actor {
 public:
  virtual ~Actor() = default;
  virtual std::vector<MotionInfo> motions() const = 0;
  // Throws mugen::Error naming the actor and listing the motions when `motion` is unknown.
  virtual PosedActor pose(const std::string& motion, double t_seconds) const = 0;
};

// "builtin", "builtin:KEY=VALUE,..." (a varied built-in performer, builtin_style.h) or a path to
// a .glb/.gltf file. Throws mugen::Error (file or key, why) on a bad file or spec.
std::unique_ptr<Actor> loadActor(const std::string& spec, const ActorPlacement& placement);

}  // namespace mugen::studio
