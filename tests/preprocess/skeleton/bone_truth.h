// Skeletons against the virtual studio's ground truth (ground_truth/frame_N.json: the posed
// actor's joints with their parents). Joint names are classified by what they contain, so that
// the built-in actor ("l_elbow") and Mixamo rigs such as the Soldier ("mixamorig:LeftForeArm")
// are read alike.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cctype>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/skeleton.h"
#include "core/union_find.h"

namespace mugen::skeleton::test {

// The body region a joint belongs to, and whether the bone ending at it is a limb's distal bone
// (lower arm or hand, lower leg or foot, head): where a limb's skeleton endpoint belongs.
enum class Region { kTorso, kHead, kLeftArm, kRightArm, kLeftLeg, kRightLeg };

struct TruthJoint {
  std::string name;
  int parent = -1;
  Eigen::Vector3d position;
  Region region = Region::kTorso;
  bool distal = false;  // the bone parent -> this joint is distal
  // The limb bone parent -> this joint is one of the eight the coverage bar names (upper/lower
  // arm, upper/lower leg): 0 when not.
  int limb_bone = 0;
};

inline std::string lower(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}
inline bool has(const std::string& s, const char* w) { return s.find(w) != std::string::npos; }

// Classifies one joint by its name ("l_knee", "mixamorig:LeftLeg").
inline void classify(TruthJoint& j) {
  std::string n = lower(j.name);
  if (const auto colon = n.rfind(':'); colon != std::string::npos) n = n.substr(colon + 1);
  const bool left = n.rfind("l_", 0) == 0 || has(n, "left");
  const bool right = n.rfind("r_", 0) == 0 || has(n, "right");
  const bool arm = has(n, "shoulder") || has(n, "arm") || has(n, "elbow") || has(n, "wrist") ||
                   has(n, "hand") || has(n, "finger") || has(n, "thumb") || has(n, "index") ||
                   has(n, "middle") || has(n, "ring") || has(n, "pinky");
  const bool leg = has(n, "hip") || has(n, "leg") || has(n, "knee") || has(n, "ankle") ||
                   has(n, "foot") || has(n, "toe");
  if ((left || right) && arm) {
    j.region = left ? Region::kLeftArm : Region::kRightArm;
    j.distal = has(n, "wrist") || has(n, "hand") || has(n, "finger") || has(n, "thumb") ||
               has(n, "index") || has(n, "middle") || has(n, "ring") || has(n, "pinky");
    // Upper arm ends at the elbow ("l_elbow", "LeftForeArm"), lower arm at the wrist.
    if (has(n, "elbow") || n.ends_with("forearm")) j.limb_bone = 1;
    if (has(n, "wrist") || n.ends_with("lefthand") || n.ends_with("righthand")) j.limb_bone = 2;
  } else if ((left || right) && leg) {
    j.region = left ? Region::kLeftLeg : Region::kRightLeg;
    j.distal = has(n, "ankle") || has(n, "foot") || has(n, "toe");
    // Upper leg ends at the knee ("l_knee", "LeftLeg"), lower leg at the ankle ("LeftFoot").
    if (has(n, "knee") || n.ends_with("leftleg") || n.ends_with("rightleg")) j.limb_bone = 3;
    if (has(n, "ankle") || n.ends_with("leftfoot") || n.ends_with("rightfoot")) j.limb_bone = 4;
  } else if (has(n, "head") || has(n, "neck")) {
    j.region = Region::kHead;
    j.distal = has(n, "head");
  }
}

inline std::vector<TruthJoint> truthJoints(const nlohmann::json& gt) {
  std::vector<TruthJoint> out;
  for (const auto& j : gt.at("joints")) {
    TruthJoint t;
    t.name = j.at("name").get<std::string>();
    t.parent = j.at("parent").get<int>();
    const auto& p = j.at("position");
    t.position = Eigen::Vector3d(p[0].get<double>(), p[1].get<double>(), p[2].get<double>());
    classify(t);
    out.push_back(t);
  }
  return out;
}

inline double pointSegment(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                           const Eigen::Vector3d& b, double* t_out = nullptr) {
  const Eigen::Vector3d ab = b - a;
  const double l2 = ab.squaredNorm();
  const double t = l2 > 0 ? std::clamp((p - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
  if (t_out) *t_out = t;
  return (p - (a + t * ab)).norm();
}

// Distance from p to the nearest bone (parent -> joint segment); *bone gets the joint index.
inline double nearestBone(const std::vector<TruthJoint>& joints, const Eigen::Vector3d& p,
                          int* bone = nullptr) {
  double best = 1e9;
  for (int j = 0; j < int(joints.size()); ++j) {
    if (joints[j].parent < 0) continue;
    const double d = pointSegment(p, joints[joints[j].parent].position, joints[j].position);
    if (d < best) {
      best = d;
      if (bone) *bone = j;
    }
  }
  return best;
}

struct FrameScore {
  bool human_topology = false;  // 5 endpoints: both hands, both feet, head; one tree
  int parts = 0, endpoints = 0, components = 0, loops = 0;
  size_t points = 0, points_near = 0;  // skeleton points, those within `tolerance` of a bone
  double max_distance = 0;             // metres, the farthest skeleton point from every bone
  // Where that point is: the joint ending its nearest bone, and how far along its part it lies
  // (0 at the part's start, 1 at its end).
  std::string max_bone;
  double max_along = 0;
  // Per limb bone (left upper arm, left lower arm, right ..., left upper leg, ...): the
  // fraction of its length with skeleton points beside it.
  std::map<std::string, double> coverage;
  double min_coverage = 1;
  std::string why;  // what is not human about the topology
};

// Scores one frame's skeleton. A limb bone is covered where a skeleton segment (two consecutive
// part points) lies within `tolerance` of it: the segment's projection onto the bone is marked.
inline FrameScore scoreSkeleton(const Skeleton& s, const std::vector<TruthJoint>& joints,
                                double tolerance = 0.04) {
  FrameScore f;
  f.parts = int(s.parts.size());
  // Components and loops of the part graph.
  std::vector<int> root(s.nodes.size());
  for (size_t i = 0; i < root.size(); ++i) root[i] = int(i);
  for (const auto& p : s.parts) root[findRoot(root, p.start_node)] = findRoot(root, p.end_node);
  for (size_t i = 0; i < root.size(); ++i) f.components += findRoot(root, int(i)) == int(i);
  f.loops = f.parts - int(s.nodes.size()) + f.components;

  std::map<Region, int> distal_ends;
  for (const auto& n : s.nodes) {
    if (n.kind != SkeletonNode::Kind::kEndpoint) continue;
    ++f.endpoints;
    int bone = -1;
    nearestBone(joints, n.position.cast<double>(), &bone);
    if (bone >= 0 && joints[bone].distal && joints[bone].region != Region::kTorso)
      ++distal_ends[joints[bone].region];
    else if (bone >= 0)
      f.why += " endpoint at " + joints[bone].name + ";";
  }
  const Region wanted[] = {Region::kHead, Region::kLeftArm, Region::kRightArm, Region::kLeftLeg,
                           Region::kRightLeg};
  bool all = true;
  for (Region r : wanted) all = all && distal_ends[r] == 1;
  if (!all) f.why += " the five extremities are not one endpoint each;";
  if (f.components != 1) f.why += " " + std::to_string(f.components) + " components;";
  if (f.loops != 0) f.why += " " + std::to_string(f.loops) + " loops;";
  f.human_topology = s.valid && all && f.endpoints == 5 && f.components == 1 && f.loops == 0;
  if (f.endpoints != 5) f.why += " " + std::to_string(f.endpoints) + " endpoints;";

  for (const auto& p : s.parts)
    for (size_t i = 0; i < p.points.size(); ++i) {
      int bone = -1;
      const double d = nearestBone(joints, p.points[i].cast<double>(), &bone);
      ++f.points;
      f.points_near += d <= tolerance;
      if (d > f.max_distance) {
        f.max_distance = d;
        f.max_bone = bone >= 0 ? joints[bone].name : "";
        f.max_along = p.points.size() > 1 ? double(i) / double(p.points.size() - 1) : 0;
      }
    }

  for (int j = 0; j < int(joints.size()); ++j) {
    const TruthJoint& J = joints[j];
    if (J.limb_bone == 0 || J.parent < 0) continue;
    const Eigen::Vector3d a = joints[J.parent].position, b = J.position;
    const double len = (b - a).norm();
    const int bins = std::max(1, int(std::ceil(len / 0.005)));
    std::vector<uint8_t> covered(bins, 0);
    for (const auto& p : s.parts)
      for (size_t i = 0; i + 1 < p.points.size(); ++i) {
        double t0, t1;
        const double d0 = pointSegment(p.points[i].cast<double>(), a, b, &t0);
        const double d1 = pointSegment(p.points[i + 1].cast<double>(), a, b, &t1);
        if (d0 > tolerance || d1 > tolerance) continue;
        const int lo = int(std::floor(std::min(t0, t1) * bins));
        const int hi = int(std::ceil(std::max(t0, t1) * bins));
        for (int k = std::max(0, lo); k < std::min(bins, std::max(hi, lo + 1)); ++k) covered[k] = 1;
      }
    size_t c = 0;
    for (uint8_t x : covered) c += x;
    const double frac = double(c) / bins;
    static const char* kBone[] = {"", "upper_arm", "lower_arm", "upper_leg", "lower_leg"};
    const char* side = J.region == Region::kLeftArm || J.region == Region::kLeftLeg ? "left_" : "right_";
    f.coverage[std::string(side) + kBone[J.limb_bone]] = frac;
    f.min_coverage = std::min(f.min_coverage, frac);
  }
  if (f.coverage.size() != 8) f.min_coverage = 0;  // a rig whose limbs the names miss
  return f;
}

}  // namespace mugen::skeleton::test
