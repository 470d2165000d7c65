#include "core/camera_json.h"

#include <sstream>

namespace mugen {

using nlohmann::json;

json distortionToJson(const Distortion& d) {
  return {{"k1", d.k1}, {"k2", d.k2}, {"p1", d.p1}, {"p2", d.p2}, {"k3", d.k3}};
}

Distortion distortionFromJson(const JsonFields& f, const json& d, const std::string& path) {
  Distortion out;
  if (d.is_array()) {
    const std::vector<double> k = f.numbers(d, path, 5);
    out.k1 = k[0], out.k2 = k[1], out.p1 = k[2], out.p2 = k[3], out.k3 = k[4];
    return out;
  }
  out.k1 = f.number(d, path, "k1");
  out.k2 = f.number(d, path, "k2");
  out.p1 = f.number(d, path, "p1");
  out.p2 = f.number(d, path, "p2");
  out.k3 = f.number(d, path, "k3");
  return out;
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
  if (j.contains("distortion")) cam.distortion = distortionFromJson(f, j["distortion"], path + ".distortion");
  const json& pose = f.member(j, path, "cam_from_world");
  const std::string pp = path + ".cam_from_world";
  const json& rot = f.member(pose, pp, "rotation");
  const std::string rp = pp + ".rotation";
  if (!rot.is_array() || rot.size() != 3)
    f.fail(rp, "expected 3 rows of 3 numbers (a 3x3 rotation matrix)");
  Eigen::Matrix3d r;
  for (int i = 0; i < 3; ++i) r.row(i) = f.vec3(rot[i], rp + "[" + std::to_string(i) + "]");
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
  cam.cam_from_world.translation() = f.vec3(f.member(pose, pp, "translation"), pp + ".translation");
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
          {"distortion", distortionToJson(c.distortion)},
          {"cam_from_world", {{"rotation", rot}, {"translation", {t.x(), t.y(), t.z()}}}}};
}

}  // namespace mugen
