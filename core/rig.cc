#include "core/rig.h"

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "core/camera_json.h"
#include "core/error.h"
#include "core/fileio.h"

namespace mugen {

using nlohmann::json;

namespace {

constexpr const char* kRigFormat = "mugen.rig";
constexpr int kRigVersion = 1;

}  // namespace

const Camera* Rig::find(const std::string& camera_name) const {
  for (const Camera& c : cameras)
    if (c.name == camera_name) return &c;
  return nullptr;
}

const Camera& Rig::at(const std::string& camera_name) const {
  const Camera* c = find(camera_name);
  if (!c) {
    std::string names;
    for (const Camera& k : cameras) names += (names.empty() ? "" : ", ") + k.name;
    throw Error("rig '" + name + "'",
                "no camera named '" + camera_name + "' (cameras: " + names + ")");
  }
  return *c;
}

void Rig::validate(const std::string& where) const {
  MUGEN_CHECK(!cameras.empty(), where, "rig '" << name << "' has no cameras");
  std::set<std::string> seen;
  for (size_t i = 0; i < cameras.size(); ++i) {
    cameras[i].validate(where);
    MUGEN_CHECK(seen.insert(cameras[i].name).second, where,
                "cameras[" << i << "].name: duplicate camera name '" << cameras[i].name << "'");
  }
  if (capture_volume) {
    const auto& v = *capture_volume;
    MUGEN_CHECK(v.min().allFinite() && v.max().allFinite(), where,
                "capture_volume: not finite");
    MUGEN_CHECK((v.max().array() > v.min().array()).all(), where,
                "capture_volume: max must exceed min on every axis");
  }
}

Rig Rig::load(const std::string& path) {
  const json j = readJsonFile(path);
  JsonFields f(path);
  if (!j.is_object()) f.fail("(top level)", std::string("expected an object, got ") + j.type_name());
  if (j.contains("format")) {
    const std::string format = f.string(j, "", "format");
    if (format != kRigFormat) f.fail("format", "expected \"mugen.rig\", got \"" + format + "\"");
  }
  if (j.contains("version")) {
    const int version = f.integer(j, "", "version");
    if (version > kRigVersion)
      f.fail("version", "version " + std::to_string(version) +
                            " is newer than this program reads (" + std::to_string(kRigVersion) +
                            ")");
  }
  Rig rig;
  if (j.contains("name")) rig.name = f.string(j, "", "name");
  const json& cams = f.member(j, "", "cameras");
  if (!cams.is_array()) f.fail("cameras", std::string("expected an array, got ") + cams.type_name());
  for (size_t i = 0; i < cams.size(); ++i)
    rig.cameras.push_back(cameraFromJson(f, cams[i], "cameras[" + std::to_string(i) + "]"));
  if (j.contains("capture_volume") && !j["capture_volume"].is_null()) {
    const json& v = j["capture_volume"];
    rig.capture_volume = Eigen::AlignedBox3d(
        f.vec3(f.member(v, "capture_volume", "min"), "capture_volume.min"),
        f.vec3(f.member(v, "capture_volume", "max"), "capture_volume.max"));
  }
  rig.validate(path);
  return rig;
}

void Rig::save(const std::string& path) const {
  validate("rig '" + name + "' (saving to " + path + ")");
  json j = {{"format", kRigFormat}, {"version", kRigVersion}, {"name", name}};
  json cams = json::array();
  for (const Camera& c : cameras) cams.push_back(cameraToJson(c));
  j["cameras"] = std::move(cams);
  if (capture_volume) {
    const auto& v = *capture_volume;
    j["capture_volume"] = {{"min", {v.min().x(), v.min().y(), v.min().z()}},
                           {"max", {v.max().x(), v.max().y(), v.max().z()}}};
  }
  writeJsonAtomic(path, j);
}

Rig transformRig(const Rig& rig, const Eigen::Isometry3d& new_from_old) {
  const Eigen::Matrix3d r = new_from_old.linear();
  MUGEN_CHECK(new_from_old.matrix().allFinite(), "transformRig", "transform is not finite");
  const double ortho = (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  MUGEN_CHECK(ortho < 1e-6 && r.determinant() > 0, "transformRig",
              "transform is not rigid (|R^T R - I| = " << ortho << ", det " << r.determinant()
                                                      << ")");
  const Eigen::Isometry3d old_from_new = new_from_old.inverse();
  Rig out = rig;
  for (Camera& c : out.cameras) c.cam_from_world = c.cam_from_world * old_from_new;
  if (rig.capture_volume) {
    Eigen::AlignedBox3d box;
    for (int i = 0; i < 8; ++i)
      box.extend(new_from_old *
                 rig.capture_volume->corner(static_cast<Eigen::AlignedBox3d::CornerType>(i)));
    out.capture_volume = box;
  }
  return out;
}

Eigen::Isometry3d zUpFromUp(const Eigen::Vector3d& old_up) {
  MUGEN_CHECK(old_up.allFinite() && old_up.norm() > 1e-12, "zUpFromUp",
              "the up vector must be finite and non-zero");
  const Eigen::Vector3d up = old_up.normalized();
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  if (up.z() < -1 + 1e-12) {
    t.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  } else {
    t.linear() = Eigen::Quaterniond::FromTwoVectors(up, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  }
  return t;
}

}  // namespace mugen
