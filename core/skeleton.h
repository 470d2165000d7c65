// A curve skeleton: ordered polylines ("parts") joined at nodes (junctions and endpoints).
// Each part runs from the end nearer the skeleton's centroid (start) to the other (end), as the
// reference method orders them.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

namespace mugen {

struct SkeletonNode {
  Eigen::Vector3f position;
  enum class Kind : uint8_t { kEndpoint = 0, kJunction = 1, kIsolated = 2 } kind = Kind::kEndpoint;
};

struct SkeletonPart {
  std::vector<Eigen::Vector3f> points;  // ordered start -> end, includes both end nodes' points
  int start_node = -1;                  // index into Skeleton::nodes
  int end_node = -1;
  std::string label;  // optional body-part label ("right_arm", ...), empty when unknown
};

struct Skeleton {
  std::vector<SkeletonNode> nodes;
  std::vector<SkeletonPart> parts;
  // False when thinning failed for this frame (no match is possible with it).
  bool valid = true;

  size_t partCount() const { return parts.size(); }
  size_t pointCount() const;
  Eigen::Vector3f centroid() const;  // mean of all part points
  int endpointCount() const;
  int junctionCount() const;

  // Node indices in range, parts non-empty and their end points at their nodes.
  void validate(const std::string& where) const;
};

nlohmann::json toJson(const Skeleton& s);
Skeleton skeletonFromJson(const nlohmann::json& j, const std::string& where);

}  // namespace mugen
