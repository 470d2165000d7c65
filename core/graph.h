// The motion graph (graph.json): clips, transitions between their frames with the transition
// clip that joins them, and loops. Waits are computed where they are needed (core/graph_paths.h).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

namespace mugen {

// The transform that places a transition's target clip in its source clip's frame:
// p_source = R_z(yaw) * p_target + translation (yaw in radians about +Z). Every place that aligns
// a target to its source composes it here.
Eigen::Isometry3d sourceFromTarget(double yaw, const Eigen::Vector3d& translation);

struct GraphClip {
  std::string name;
  std::string file;  // relative to the graph folder
  uint32_t frames = 0;
  double fps = 30;
};

struct Transition {
  int from_clip = -1;
  uint32_t from_frame = 0;  // last frame of the source played before the transition
  int to_clip = -1;
  uint32_t to_frame = 0;  // first frame of the target played after the transition
  double cost = 0;        // mean distance per skeleton point over the window, metres
  // Aligns the target to the source (sourceFromTarget): stored as the turn about +Z and the
  // translation that graph.json holds.
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  double yaw = 0;          // radians about +Z
  std::string clip_file;   // transition clip, relative to the graph folder; empty: cut
  uint32_t length = 0;     // frames in the transition clip
  Eigen::Isometry3d sourceFromTarget() const { return mugen::sourceFromTarget(yaw, translation); }
};

struct Loop {
  int clip = -1;
  int transition = -1;  // index of the transition that closes the loop
};

struct MotionGraph {
  std::vector<GraphClip> clips;
  std::vector<Transition> transitions;
  std::vector<Loop> loops;
  // wait[c][f][d]: frames from frame f of clip c until clip d can be playing (0 when c == d),
  // -1 when unreachable. Empty when not computed. The linker's working table (exits for
  // --max-wait, the report's waits): save() does not write it; load() reads it from older files.
  std::vector<std::vector<std::vector<int32_t>>> wait;

  int clipIndex(const std::string& name) const;  // -1 when absent
  void validate(const std::string& where) const;

  static MotionGraph load(const std::string& path);  // throws mugen::Error (file, field, why)
  void save(const std::string& path) const;          // atomic
};

}  // namespace mugen
