#include "core/take_json.h"

#include <cmath>
#include <ctime>
#include <set>

#include "core/error.h"
#include "core/take_layout.h"

using nlohmann::json;

namespace mugen::take_detail {

namespace {

template <typename T>
T field(const json& j, const char* key, const std::string& where) {
  if (!j.contains(key)) throw Error(where, std::string("missing field \"") + key + "\"");
  try {
    return j.at(key).get<T>();
  } catch (const json::exception& e) {
    throw Error(where, std::string("field \"") + key + "\" has the wrong type: " + e.what());
  }
}

}  // namespace

std::string nowIso8601() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

json infoToJson(const TakeInfo& info) {
  json j;
  j["version"] = info.version;
  j["source"] = info.source;
  j["fps"] = info.fps;
  j["frame_count"] = info.frame_count;
  j["created"] = info.created;
  j["status"] = info.status;
  j["error"] = info.error;
  j["has_ground_truth"] = info.has_ground_truth;
  j["dropped_sets"] = info.dropped_sets;
  j["incomplete_sets"] = info.incomplete_sets;
  j["codec"] = info.codec;
  j["raw_fallback_frames"] = info.rawFallbackFrames();
  json cams = json::array();
  for (const auto& c : info.cameras) {
    cams.push_back({{"name", c.name},
                    {"serial", c.serial},
                    {"width", c.width},
                    {"height", c.height},
                    {"pixel_format", pixelFormatName(c.format)},
                    {"frames_recorded", c.frames_recorded},
                    {"dropped", c.dropped},
                    {"incomplete", c.incomplete},
                    {"raw_fallback", c.raw_fallback}});
    if (c.masks) cams.back()["masks"] = true;
  }
  j["cameras"] = cams;
  return j;
}

TakeInfo infoFromJson(const json& j, const std::string& path) {
  MUGEN_CHECK(j.is_object(), path, "take.json is not a JSON object");
  TakeInfo info;
  info.version = field<uint32_t>(j, "version", path);
  MUGEN_CHECK(info.version >= 1 && info.version <= kFormatVersion, path + ": field \"version\"",
              "take version " << info.version << " is not supported (this reader knows 1.."
                              << kFormatVersion << ")");
  info.source = field<std::string>(j, "source", path);
  info.fps = field<double>(j, "fps", path);
  MUGEN_CHECK(std::isfinite(info.fps) && info.fps > 0, path + ": field \"fps\"",
              "frame rate must be positive and finite, got " << info.fps);
  info.frame_count = field<uint32_t>(j, "frame_count", path);
  info.created = j.value("created", std::string());
  info.status = field<std::string>(j, "status", path);
  info.error = j.value("error", std::string());
  info.has_ground_truth = j.value("has_ground_truth", false);
  info.dropped_sets = j.value("dropped_sets", uint64_t{0});
  info.incomplete_sets = field<std::vector<uint32_t>>(j, "incomplete_sets", path);
  // Takes from before frame compression have no codec: raw.
  info.codec = j.contains("codec") ? field<std::string>(j, "codec", path) : std::string("raw");
  FrameEncoding enc;
  MUGEN_CHECK(parseFrameEncoding(info.codec, &enc), path + ": field \"codec\"",
              "unknown frame codec \"" << info.codec << "\"");
  MUGEN_CHECK(j.contains("cameras") && j["cameras"].is_array(), path,
              "missing array field \"cameras\"");
  std::set<std::string> names;
  for (size_t i = 0; i < j["cameras"].size(); ++i) {
    const json& c = j["cameras"][i];
    const std::string where = path + ": cameras[" + std::to_string(i) + "]";
    MUGEN_CHECK(c.is_object(), where, "not an object");
    TakeCamera cam;
    cam.name = field<std::string>(c, "name", where);
    MUGEN_CHECK(validCameraName(cam.name), where + ".name",
                "camera name \"" << cam.name << "\" is not a valid file name");
    MUGEN_CHECK(names.insert(cam.name).second, where + ".name",
                "camera name \"" << cam.name << "\" appears twice");
    cam.serial = c.value("serial", std::string());
    cam.width = field<int>(c, "width", where);
    cam.height = field<int>(c, "height", where);
    MUGEN_CHECK(cam.width > 0 && cam.height > 0 && cam.width <= 16384 && cam.height <= 16384,
                where, "image size " << cam.width << "x" << cam.height << " is invalid");
    const auto pf = field<std::string>(c, "pixel_format", where);
    MUGEN_CHECK(parsePixelFormat(pf, &cam.format), where + ".pixel_format",
                "unknown pixel format \"" << pf << "\"");
    cam.frames_recorded = c.value("frames_recorded", uint64_t{0});
    cam.dropped = c.value("dropped", uint64_t{0});
    cam.incomplete = c.value("incomplete", uint64_t{0});
    cam.raw_fallback = c.value("raw_fallback", uint64_t{0});
    cam.masks = c.value("masks", false);
    info.cameras.push_back(cam);
  }
  MUGEN_CHECK(!info.cameras.empty(), path, "take lists no cameras");
  for (uint32_t s : info.incomplete_sets)
    MUGEN_CHECK(s < info.frame_count, path + ": field \"incomplete_sets\"",
                "frame set " << s << " is past the frame count " << info.frame_count);
  return info;
}

}  // namespace mugen::take_detail
