// What the virtual studio keeps of a glTF 2.0 asset: the node hierarchy with rest transforms,
// mesh primitives as triangle lists with per-vertex colours already resolved from the material
// (base colour factor x vertex colour x base-colour texture), skins and animations. Read once by
// readGltf(); tinygltf stays inside gltf_read.cc.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "capture/studio/animation.h"
#include "capture/studio/skinning.h"
#include "core/image.h"
#include "core/mesh.h"

namespace mugen::studio {

struct GltfNode {
  std::string name;
  int parent = -1;
  std::vector<int> children;
  // The local transform: `matrix` when the file gives one (not animatable), else T * R * S.
  bool has_matrix = false;
  Eigen::Matrix4d matrix = Eigen::Matrix4d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();
  std::vector<double> weights;  // morph target weights (node's, else the mesh's defaults)
  int mesh = -1;
  int skin = -1;
};

struct GltfMorphTarget {
  std::vector<Eigen::Vector3f> positions;  // displacements, empty or one per vertex
  std::vector<Eigen::Vector3f> normals;
};

struct GltfPrimitive {
  std::vector<Eigen::Vector3f> positions;
  std::vector<Eigen::Vector3f> normals;  // empty when the file has none (computed after posing)
  std::vector<Eigen::Vector2f> uvs;      // the base-colour texture's set; empty if untextured
  std::vector<Rgb> colors;               // one per vertex, sRGB
  std::vector<Triangle> triangles;       // counter-clockwise, as glTF winds front faces
  std::vector<GltfMorphTarget> targets;
  SkinBinding skin;                      // empty when the primitive has no JOINTS_0/WEIGHTS_0
  int material = -1;
};

struct GltfMesh {
  std::vector<GltfPrimitive> primitives;
};

struct GltfSkin {
  std::vector<int> joints;                    // node indices
  std::vector<Eigen::Matrix4d> inverse_bind;  // one per joint
};

struct GltfChannel {
  enum class Path { kTranslation, kRotation, kScale, kWeights };
  int node = -1;
  Path path = Path::kTranslation;
  KeyframeTrack track;
};

struct GltfAnimation {
  std::string name;
  double duration = 0;  // last key time over all channels
  std::vector<GltfChannel> channels;
};

struct GltfMaterial {
  std::string name;
  Rgb base_color = {255, 255, 255};  // sRGB of baseColorFactor
  Image texture;  // RGB8, baseColorFactor already applied; empty if the material has none
};

struct GltfAsset {
  std::string path;
  std::vector<GltfNode> nodes;
  std::vector<GltfMesh> meshes;
  std::vector<GltfSkin> skins;
  std::vector<GltfAnimation> animations;
  std::vector<GltfMaterial> materials;
  std::vector<int> scene_roots;  // the default scene's root nodes
};

// Reads a .glb or .gltf file (embedded or side-by-side buffers and images). Throws mugen::Error
// naming the file and what is wrong (not glTF, truncated, an accessor out of its buffer, ...).
GltfAsset readGltf(const std::string& path);

// The local transform of node n with its rest values.
Eigen::Matrix4d localMatrix(const GltfNode& n);
Eigen::Matrix4d composeTrs(const Eigen::Vector3d& t, const Eigen::Quaterniond& r,
                           const Eigen::Vector3d& s);

}  // namespace mugen::studio
