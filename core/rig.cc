#include "core/rig.h"

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "core/error.h"
#include "core/fileio.h"

namespace mugen {

using nlohmann::json;

namespace {

constexpr const char* kRigFormat = "mugen.rig";
constexpr int kRigVersion = 1;

// Reads typed fields out of rig.json, naming the JSON path of whatever is wrong.
class JsonFields {
 public:
  explicit JsonFields(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void fail(const std::string& field, const std::string& why) const {
    throw Error(file_, field + ": " + why);
  }

  const json& member(const json& obj, const std::string& path, const char* key) const {
    if (!obj.is_object()) fail(path, std::string("expected an object, got ") + obj.type_name());
    auto it = obj.find(key);
    if (it == obj.end()) fail(join(path, key), "missing");
    return *it;
  }

  double number(const json& obj, const std::string& path, const char* key) const {
    const json& v = member(obj, path, key);
    if (!v.is_number())
      fail(join(path, key), std::string("expected a number, got ") + v.type_name());
    const double d = v.get<double>();
    if (!std::isfinite(d)) fail(join(path, key), "not a finite number");
    return d;
  }

  int integer(const json& obj, const std::string& path, const char* key) const {
    const json& v = member(obj, path, key);
    if (!v.is_number_integer())
      fail(join(path, key), std::string("expected an integer, got ") + v.dump());
    const auto i = v.get<long long>();
    if (i < 0 || i > 1 << 20) fail(join(path, key), "out of range: " + std::to_string(i));
    return static_cast<int>(i);
  }

  std::string string(const json& obj, const std::string& path, const char* key) const {
    const json& v = member(obj, path, key);
    if (!v.is_string())
      fail(join(path, key), std::string("expected a string, got ") + v.type_name());
    return v.get<std::string>();
  }

  // A JSON array of exactly n finite numbers.
  std::vector<double> numbers(const json& v, const std::string& path, size_t n) const {
    if (!v.is_array()) fail(path, std::string("expected an array, got ") + v.type_name());
    if (v.size() != n)
      fail(path, "expected " + std::to_string(n) + " values, got " + std::to_string(v.size()));
    std::vector<double> out;
    for (size_t i = 0; i < n; ++i) {
      const std::string p = path + "[" + std::to_string(i) + "]";
      if (!v[i].is_number()) fail(p, std::string("expected a number, got ") + v[i].type_name());
      out.push_back(v[i].get<double>());
      if (!std::isfinite(out.back())) fail(p, "not a finite number");
    }
    return out;
  }

  static std::string join(const std::string& path, const char* key) {
    return path.empty() ? key : path + "." + key;
  }

 private:
  std::string file_;
};

Eigen::Vector3d vec3(const JsonFields& f, const json& v, const std::string& path) {
  const auto n = f.numbers(v, path, 3);
  return {n[0], n[1], n[2]};
}

Camera cameraFromJson(const JsonFields& f, const json& j, const std::string& path) {
  Camera cam;
  cam.name = f.string(j, path, "name");
  if (cam.name.empty()) f.fail(path + ".name", "empty");
  if (j.is_object() && j.contains("serial")) cam.serial = f.string(j, path, "serial");
  cam.width = f.integer(j, path, "width");
  cam.height = f.integer(j, path, "height");
  cam.fx = f.number(j, path, "fx");
  cam.fy = f.number(j, path, "fy");
  cam.cx = f.number(j, path, "cx");
  cam.cy = f.number(j, path, "cy");
  if (j.contains("distortion")) {
    const json& d = j["distortion"];
    const std::string dp = path + ".distortion";
    cam.distortion.k1 = f.number(d, dp, "k1");
    cam.distortion.k2 = f.number(d, dp, "k2");
    cam.distortion.p1 = f.number(d, dp, "p1");
    cam.distortion.p2 = f.number(d, dp, "p2");
    cam.distortion.k3 = f.number(d, dp, "k3");
  }
  const json& pose = f.member(j, path, "cam_from_world");
  const std::string pp = path + ".cam_from_world";
  const json& rot = f.member(pose, pp, "rotation");
  const std::string rp = pp + ".rotation";
  if (!rot.is_array() || rot.size() != 3)
    f.fail(rp, "expected 3 rows of 3 numbers (a 3x3 rotation matrix)");
  Eigen::Matrix3d r;
  for (int i = 0; i < 3; ++i) r.row(i) = vec3(f, rot[i], rp + "[" + std::to_string(i) + "]");
  const double det = r.determinant();
  if (std::abs(det) < 1e-9) f.fail(rp, "singular matrix (det " + std::to_string(det) + ")");
  const double ortho = (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (ortho > 1e-6) {
    std::ostringstream os;
    os << "not orthonormal (|R^T R - I| = " << ortho << ")";
    f.fail(rp, os.str());
  }
  if (det < 0) f.fail(rp, "a reflection (det " + std::to_string(det) + "), not a rotation");
  cam.cam_from_world.linear() = r;
  cam.cam_from_world.translation() = vec3(f, f.member(pose, pp, "translation"), pp + ".translation");
  return cam;
}

json cameraToJson(const Camera& c) {
  const Eigen::Matrix3d r = c.cam_from_world.linear();
  const Eigen::Vector3d t = c.cam_from_world.translation();
  json rot = json::array();
  for (int i = 0; i < 3; ++i) rot.push_back({r(i, 0), r(i, 1), r(i, 2)});
  return {{"name", c.name},
          {"serial", c.serial},
          {"width", c.width},
          {"height", c.height},
          {"fx", c.fx},
          {"fy", c.fy},
          {"cx", c.cx},
          {"cy", c.cy},
          {"distortion",
           {{"k1", c.distortion.k1},
            {"k2", c.distortion.k2},
            {"p1", c.distortion.p1},
            {"p2", c.distortion.p2},
            {"k3", c.distortion.k3}}},
          {"cam_from_world", {{"rotation", rot}, {"translation", {t.x(), t.y(), t.z()}}}}};
}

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
        vec3(f, f.member(v, "capture_volume", "min"), "capture_volume.min"),
        vec3(f, f.member(v, "capture_volume", "max"), "capture_volume.max"));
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
