#include "core/skeleton.h"

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/json_fields.h"

namespace mugen {
namespace {

// Parts carry copies of their end nodes' positions; JSON and clip round trips keep floats
// exact, so the tolerance only absorbs arithmetic in the code that builds skeletons.
constexpr float kEndTolerance = 1e-4f;

const char* kindName(SkeletonNode::Kind k) {
  switch (k) {
    case SkeletonNode::Kind::kEndpoint: return "endpoint";
    case SkeletonNode::Kind::kJunction: return "junction";
    case SkeletonNode::Kind::kIsolated: return "isolated";
  }
  return "?";
}

nlohmann::json vec(const Eigen::Vector3f& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); }

Eigen::Vector3f vecFrom(const nlohmann::json& j, const std::string& where) {
  const Eigen::Vector3f v = vec3FromJson(j, where).cast<float>();
  MUGEN_CHECK(v.allFinite(), where, "non-finite coordinate");
  return v;
}

}  // namespace

size_t Skeleton::pointCount() const {
  size_t n = 0;
  for (const auto& p : parts) n += p.points.size();
  return n;
}

Eigen::Vector3f Skeleton::centroid() const {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  size_t n = 0;
  for (const auto& p : parts)
    for (const auto& q : p.points) sum += q.cast<double>(), ++n;
  return n ? Eigen::Vector3f((sum / double(n)).cast<float>()) : Eigen::Vector3f::Zero();
}

int Skeleton::endpointCount() const {
  int n = 0;
  for (const auto& node : nodes) n += node.kind == SkeletonNode::Kind::kEndpoint;
  return n;
}

int Skeleton::junctionCount() const {
  int n = 0;
  for (const auto& node : nodes) n += node.kind == SkeletonNode::Kind::kJunction;
  return n;
}

void Skeleton::validate(const std::string& where) const {
  const int n = int(nodes.size());
  for (int i = 0; i < n; ++i) {
    MUGEN_CHECK(nodes[i].position.allFinite(), where, "node " << i << " has a non-finite position");
    MUGEN_CHECK(uint8_t(nodes[i].kind) <= uint8_t(SkeletonNode::Kind::kIsolated), where,
                "node " << i << " has unknown kind " << int(nodes[i].kind));
  }
  for (size_t i = 0; i < parts.size(); ++i) {
    const SkeletonPart& p = parts[i];
    MUGEN_CHECK(!p.points.empty(), where, "part " << i << " has no points");
    MUGEN_CHECK(p.start_node >= 0 && p.start_node < n, where,
                "part " << i << " start node " << p.start_node << " is out of range (" << n
                        << " nodes)");
    MUGEN_CHECK(p.end_node >= 0 && p.end_node < n, where,
                "part " << i << " end node " << p.end_node << " is out of range (" << n
                        << " nodes)");
    for (size_t k = 0; k < p.points.size(); ++k)
      MUGEN_CHECK(p.points[k].allFinite(), where,
                  "part " << i << " point " << k << " is not finite");
    MUGEN_CHECK((p.points.front() - nodes[p.start_node].position).norm() <= kEndTolerance, where,
                "part " << i << " starts at (" << p.points.front().transpose()
                        << "), not at its start node " << p.start_node << " ("
                        << nodes[p.start_node].position.transpose() << ")");
    MUGEN_CHECK((p.points.back() - nodes[p.end_node].position).norm() <= kEndTolerance, where,
                "part " << i << " ends at (" << p.points.back().transpose()
                        << "), not at its end node " << p.end_node << " ("
                        << nodes[p.end_node].position.transpose() << ")");
  }
}

nlohmann::json toJson(const Skeleton& s) {
  nlohmann::json j;
  j["valid"] = s.valid;
  j["nodes"] = nlohmann::json::array();
  for (const auto& n : s.nodes)
    j["nodes"].push_back({{"position", vec(n.position)}, {"kind", kindName(n.kind)}});
  j["parts"] = nlohmann::json::array();
  for (const auto& p : s.parts) {
    nlohmann::json jp;
    jp["start_node"] = p.start_node;
    jp["end_node"] = p.end_node;
    if (!p.label.empty()) jp["label"] = p.label;
    jp["points"] = nlohmann::json::array();
    for (const auto& q : p.points) jp["points"].push_back(vec(q));
    j["parts"].push_back(std::move(jp));
  }
  return j;
}

Skeleton skeletonFromJson(const nlohmann::json& j, const std::string& where) {
  MUGEN_CHECK(j.is_object(), where, "skeleton is not a JSON object");
  Skeleton s;
  if (j.contains("valid")) {
    MUGEN_CHECK(j["valid"].is_boolean(), where + " field valid", "is not a boolean");
    s.valid = j["valid"].get<bool>();
  }
  auto arrayField = [&](const char* name) -> const nlohmann::json& {
    MUGEN_CHECK(j.contains(name), where, "missing field '" << name << "'");
    MUGEN_CHECK(j[name].is_array(), where + " field " + name, "is not an array");
    return j[name];
  };
  const auto& jn = arrayField("nodes");
  for (size_t i = 0; i < jn.size(); ++i) {
    const std::string f = where + " field nodes[" + std::to_string(i) + "]";
    MUGEN_CHECK(jn[i].is_object(), f, "is not an object");
    MUGEN_CHECK(jn[i].contains("position"), f, "missing 'position'");
    SkeletonNode node;
    node.position = vecFrom(jn[i]["position"], f + ".position");
    if (jn[i].contains("kind")) {
      const auto& k = jn[i]["kind"];
      MUGEN_CHECK(k.is_string(), f + ".kind", "is not a string");
      const std::string ks = k.get<std::string>();
      if (ks == "endpoint") node.kind = SkeletonNode::Kind::kEndpoint;
      else if (ks == "junction") node.kind = SkeletonNode::Kind::kJunction;
      else if (ks == "isolated") node.kind = SkeletonNode::Kind::kIsolated;
      else throw Error(f + ".kind", "unknown node kind '" + ks +
                                        "' (endpoint, junction or isolated)");
    }
    s.nodes.push_back(node);
  }
  const auto& jp = arrayField("parts");
  for (size_t i = 0; i < jp.size(); ++i) {
    const std::string f = where + " field parts[" + std::to_string(i) + "]";
    MUGEN_CHECK(jp[i].is_object(), f, "is not an object");
    SkeletonPart part;
    for (const char* key : {"start_node", "end_node"}) {
      MUGEN_CHECK(jp[i].contains(key), f, "missing '" << key << "'");
      MUGEN_CHECK(jp[i][key].is_number_integer(), f + "." + key, "is not an integer");
    }
    part.start_node = jp[i]["start_node"].get<int>();
    part.end_node = jp[i]["end_node"].get<int>();
    if (jp[i].contains("label")) {
      MUGEN_CHECK(jp[i]["label"].is_string(), f + ".label", "is not a string");
      part.label = jp[i]["label"].get<std::string>();
    }
    MUGEN_CHECK(jp[i].contains("points") && jp[i]["points"].is_array(), f,
                "missing array 'points'");
    const auto& pts = jp[i]["points"];
    for (size_t k = 0; k < pts.size(); ++k)
      part.points.push_back(vecFrom(pts[k], f + ".points[" + std::to_string(k) + "]"));
    s.parts.push_back(std::move(part));
  }
  s.validate(where);
  return s;
}

}  // namespace mugen
