#include "runtime/runtime_config.h"

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/fileio.h"
#include "core/json_fields.h"

namespace mugen::runtime {

namespace {

glm::dvec3 vec3(const nlohmann::json& j, const std::string& where) {
  const Eigen::Vector3d v = vec3FromJson(j, where);
  return {v.x(), v.y(), v.z()};
}

}  // namespace

RuntimeConfig RuntimeConfig::defaults() {
  RuntimeConfig c;
  // A 2.0 m x 2.25 m wall in the plane y = -1 (facing -y), the viewer 2 m in front of it at eye
  // height; the performer stands at the origin, 1 m behind the wall as seen from the viewer.
  c.screen.lower_left = {-1.0, -1.0, 0.0};
  c.screen.lower_right = {1.0, -1.0, 0.0};
  c.screen.upper_left = {-1.0, -1.0, 2.25};
  c.head.position = {0.0, -3.0, 1.6};
  return c;
}

RuntimeConfig RuntimeConfig::load(const std::string& path) {
  RuntimeConfig c = defaults();
  const nlohmann::json j = readJsonFile(path);
  MUGEN_CHECK(j.is_object(), path, "the runtime config must be a JSON object");
  auto field = [&](const std::string& name) { return path + ": " + name; };
  try {
    if (j.contains("display")) {
      const auto& d = j["display"];
      c.eye_width = d.value("eye_width", c.eye_width);
      c.eye_height = d.value("eye_height", c.eye_height);
      c.display_hz = d.value("hz", c.display_hz);
      c.monitor = d.value("monitor", c.monitor);
      c.fullscreen = d.value("fullscreen", c.fullscreen);
      MUGEN_CHECK(c.eye_width > 0 && c.eye_height > 0 && c.eye_width <= 16384 &&
                      c.eye_height <= 16384,
                  field("display"), "eye size " << c.eye_width << "x" << c.eye_height
                                                << " is out of range");
      MUGEN_CHECK(c.display_hz > 0 && c.display_hz <= 1000, field("display.hz"),
                  "display rate " << c.display_hz << " is out of range");
    }
    if (j.contains("screen")) {
      const auto& s = j["screen"];
      c.screen.lower_left = vec3(s.at("lower_left"), field("screen.lower_left"));
      c.screen.lower_right = vec3(s.at("lower_right"), field("screen.lower_right"));
      c.screen.upper_left = vec3(s.at("upper_left"), field("screen.upper_left"));
    }
    if (j.contains("head")) {
      const auto& h = j["head"];
      c.head.position = vec3(h.at("position"), field("head.position"));
      if (h.contains("right")) c.head.right = vec3(h["right"], field("head.right"));
    }
    c.eye_separation = j.value("eye_separation", c.eye_separation);
    MUGEN_CHECK(c.eye_separation >= 0 && c.eye_separation < 0.2, field("eye_separation"),
                "eye separation " << c.eye_separation << " m is out of range [0, 0.2)");
    if (j.contains("player")) {
      const auto& p = j["player"];
      c.mode = p.value("mode", c.mode);
      c.start_clip = p.value("start_clip", c.start_clip);
      c.seed = p.value("seed", c.seed);
      if (p.contains("min_segment_s")) {
        MUGEN_CHECK(p["min_segment_s"].is_number(), field("player.min_segment_s"), "must be a number of seconds");
        c.min_segment_s = p["min_segment_s"].get<double>();
        MUGEN_CHECK(c.min_segment_s >= 0 && c.min_segment_s < 3600, field("player.min_segment_s"),
                    c.min_segment_s << " s is out of range [0, 3600)");
      }
      if (p.contains("weights")) {
        MUGEN_CHECK(p["weights"].is_object(), field("player.weights"), "must be an object {clip: weight}");
        for (auto& [k, v] : p["weights"].items()) {
          MUGEN_CHECK(v.is_number() && v.get<double>() >= 0, field("player.weights." + k),
                      "a weight must be a number >= 0");
          c.weights[k] = v.get<double>();
        }
      }
    }
    if (j.contains("render")) {
      const std::string lighting = j["render"].value("lighting", std::string("captured"));
      MUGEN_CHECK(lighting == "captured" || lighting == "relit", field("render.lighting"),
                  "unknown lighting '" << lighting << "' (captured, relit)");
      c.relight = lighting == "relit";
    }
    c.cache_frames = j.value("cache_frames", c.cache_frames);
    if (j.contains("script"))
      for (const auto& s : j["script"]) c.script.push_back({s.at("at_s").get<double>(), s.at("clip").get<std::string>()});
  } catch (const nlohmann::json::exception& e) {
    throw Error(path, std::string("bad runtime config: ") + e.what());
  }
  c.screen.validate(field("screen"));
  c.source = path;
  return c;
}

}  // namespace mugen::runtime
