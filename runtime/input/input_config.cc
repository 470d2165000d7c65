#include "runtime/input/input_config.h"

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/fileio.h"
#include "core/json_fields.h"

namespace mugen::runtime::input {

namespace {

// {"translation": [x, y, z], "rotation": [w, x, y, z]} (unit quaternion) or
// {"matrix": 4x4 row-major rigid transform}.
Eigen::Isometry3d isometry(const nlohmann::json& j, const std::string& where) {
  MUGEN_CHECK(j.is_object(), where, "expected an object with translation/rotation or matrix");
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  if (j.contains("matrix")) {
    const auto& m = j["matrix"];
    MUGEN_CHECK(m.is_array() && m.size() == 4, where + ".matrix", "expected 4 rows");
    Eigen::Matrix4d a;
    for (int r = 0; r < 4; ++r) {
      MUGEN_CHECK(m[r].is_array() && m[r].size() == 4, where + ".matrix", "row " << r << " needs 4 numbers");
      for (int c = 0; c < 4; ++c) a(r, c) = m[r][c].get<double>();
    }
    const Eigen::Matrix3d R = a.topLeftCorner<3, 3>();
    MUGEN_CHECK((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() < 1e-4 && R.determinant() > 0,
                where + ".matrix", "the rotation part is not a rotation (scale belongs in the units)");
    t.linear() = R;
    t.translation() = a.topRightCorner<3, 1>();
    return t;
  }
  if (j.contains("translation")) t.translation() = vec3FromJson(j["translation"], where + ".translation");
  if (j.contains("rotation")) {
    const auto& q = j["rotation"];
    MUGEN_CHECK(q.is_array() && q.size() == 4, where + ".rotation", "expected [w, x, y, z]");
    Eigen::Quaterniond qq(q[0].get<double>(), q[1].get<double>(), q[2].get<double>(), q[3].get<double>());
    MUGEN_CHECK(std::abs(qq.norm() - 1) < 1e-3, where + ".rotation",
                "quaternion norm " << qq.norm() << " is not 1");
    t.linear() = qq.normalized().toRotationMatrix();
  }
  return t;
}

uint16_t hexOrNumber(const nlohmann::json& j, const std::string& where) {
  long v = -1;
  if (j.is_number_integer()) v = j.get<long>();
  else if (j.is_string()) v = std::stol(j.get<std::string>(), nullptr, 0);
  MUGEN_CHECK(v >= 0 && v <= 0xffff, where, "expected a 16-bit id (number or \"0x...\")");
  return static_cast<uint16_t>(v);
}

}  // namespace

std::string TouchConfig::clipFor(const std::string& part) const {
  for (const TouchRule& r : rules)
    if (r.part == part) return r.clip;
  for (const TouchRule& r : rules)
    if (r.part == "any") return r.clip;
  return "";
}

InteractionConfig interactionConfigFromJson(const nlohmann::json& j, const std::string& where) {
  InteractionConfig c;
  auto field = [&](const std::string& name) { return where + ": " + name; };
  try {
    if (j.contains("input")) {
      const auto& in = j["input"];
      InputConfig& i = c.input;
      if (in.contains("device")) i.device = parseDeviceKind(in["device"].get<std::string>());
      if (in.contains("ids"))
        for (const auto& id : in["ids"])
          i.extra_ids.push_back({hexOrNumber(id.at("vendor"), field("input.ids.vendor")),
                                 id.contains("product") ? hexOrNumber(id["product"], field("input.ids.product"))
                                                        : uint16_t{0}});
      if (in.contains("world_from_device"))
        i.world_from_device = isometry(in["world_from_device"], field("input.world_from_device"));
      if (in.contains("tip_offset")) i.tip_offset = vec3FromJson(in["tip_offset"], field("input.tip_offset"));
      i.hydra_controller = in.value("hydra_controller", i.hydra_controller);
      MUGEN_CHECK(i.hydra_controller == 0 || i.hydra_controller == 1, field("input.hydra_controller"),
                  "must be 0 or 1");
      if (in.contains("pen")) {
        const auto& p = in["pen"];
        i.pen_layout.report_id = p.value("report_id", i.pen_layout.report_id);
        i.pen_layout.max_x = p.value("max_x", i.pen_layout.max_x);
        i.pen_layout.max_y = p.value("max_y", i.pen_layout.max_y);
        i.pen_layout.max_pressure = p.value("max_pressure", i.pen_layout.max_pressure);
        MUGEN_CHECK(i.pen_layout.max_x > 0 && i.pen_layout.max_y > 0 && i.pen_layout.max_pressure > 0,
                    field("input.pen"), "logical maxima must be positive");
        if (p.contains("area_m")) {
          i.pen_area_m = {p["area_m"].at(0).get<double>(), p["area_m"].at(1).get<double>()};
          MUGEN_CHECK(i.pen_area_m.minCoeff() > 0, field("input.pen.area_m"), "must be positive");
        }
      }
      i.spacemouse_speed_mps = in.value("spacemouse_speed_mps", i.spacemouse_speed_mps);
      i.spacemouse_report_hz = in.value("spacemouse_report_hz", i.spacemouse_report_hz);
      MUGEN_CHECK(i.spacemouse_report_hz > 0, field("input.spacemouse_report_hz"), "must be positive");
      if (in.contains("glove")) {
        const auto& g = in["glove"];
        for (size_t f = 0; f < glove::kFingers; ++f) {
          if (g.contains("open")) i.glove_calibration.open[f] = g["open"].at(f).get<uint16_t>();
          if (g.contains("bent")) i.glove_calibration.bent[f] = g["bent"].at(f).get<uint16_t>();
        }
      }
      i.reconnect_interval_s = in.value("reconnect_interval_s", i.reconnect_interval_s);
    }
    if (j.contains("touch")) {
      const auto& t = j["touch"];
      TouchConfig& tc = c.touch;
      tc.radius_m = t.value("radius_m", tc.radius_m);
      tc.release_radius_m = t.value("release_radius_m", std::max(tc.release_radius_m, tc.radius_m));
      MUGEN_CHECK(tc.radius_m > 0 && tc.release_radius_m >= tc.radius_m, field("touch"),
                  "need 0 < radius_m <= release_radius_m (got " << tc.radius_m << ", "
                                                                << tc.release_radius_m << ")");
      if (t.contains("facing")) {
        tc.facing = vec3FromJson(t["facing"], field("touch.facing"));
        tc.facing.z() = 0;
        MUGEN_CHECK(tc.facing.norm() > 1e-6, field("touch.facing"), "must have a horizontal component");
        tc.facing.normalize();
      }
      if (t.contains("rules"))
        for (const auto& r : t["rules"])
          tc.rules.push_back({r.at("part").get<std::string>(), r.at("clip").get<std::string>()});
    }
  } catch (const nlohmann::json::exception& e) {
    throw Error(where, std::string("bad input/touch config: ") + e.what());
  } catch (const std::invalid_argument& e) {
    throw Error(where, std::string("bad input/touch config: ") + e.what());
  }
  return c;
}

InteractionConfig loadInteractionConfig(const std::string& path) {
  const nlohmann::json j = readJsonFile(path);
  MUGEN_CHECK(j.is_object(), path, "the runtime config must be a JSON object");
  return interactionConfigFromJson(j, path);
}

}  // namespace mugen::runtime::input
