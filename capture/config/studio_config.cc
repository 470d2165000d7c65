#include "capture/config/studio_config.h"

#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>

#include "core/error.h"
#include "core/fileio.h"
#include "core/take_codec.h"

namespace mugen::capture {

namespace {

using nlohmann::json;

template <typename T>
T get(const json& j, const char* key, const T& fallback, const std::string& where) {
  if (!j.contains(key)) return fallback;
  try {
    return j.at(key).get<T>();
  } catch (const json::exception&) {
    throw Error(where + "." + key, "has the wrong type (" + std::string(j.at(key).type_name()) + ")");
  }
}

std::string resolve(const std::string& base_file, const std::string& p) {
  if (p.empty() || std::filesystem::path(p).is_absolute()) return p;
  return (std::filesystem::path(base_file).parent_path() / p).lexically_normal().string();
}

}  // namespace

StudioConfig StudioConfig::parse(const std::string& text, const std::string& path) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    throw Error(atOffset(path, e.byte), std::string("invalid JSON: ") + e.what());
  }
  MUGEN_CHECK(j.is_object(), path, "a studio config is a JSON object");
  StudioConfig c;
  c.path = path;
  c.name = get<std::string>(j, "name", "studio", path);
  c.rig = resolve(path, get<std::string>(j, "rig", "", path));
  c.takes_dir = resolve(path, get<std::string>(j, "takes_dir", "takes", path));
  c.socket = get<std::string>(j, "socket", c.socket, path);
  c.socket_group = get<std::string>(j, "socket_group", "", path);
  c.fps = get<double>(j, "fps", 30, path);
  MUGEN_CHECK(c.fps > 0 && c.fps <= 1000, path + ": fps", "must be in (0, 1000], got " << c.fps);
  c.fsync_interval_s = get<double>(j, "fsync_interval_s", 0.5, path);
  MUGEN_CHECK(c.fsync_interval_s > 0 && c.fsync_interval_s <= 1, path + ": fsync_interval_s",
              "must be in (0, 1] so a crash loses at most a second, got " << c.fsync_interval_s);
  c.reconnect_interval_s = get<double>(j, "reconnect_interval_s", 2, path);
  c.realtime = get<bool>(j, "realtime", true, path);
  c.codec = get<std::string>(j, "codec", c.codec, path);
  FrameEncoding enc;
  MUGEN_CHECK(parseFrameEncoding(c.codec, &enc), path + ": codec",
              "unknown frame codec \"" << c.codec << "\" (raw, zstd, zstd+left, zstd+up, lz4, lz4+left, ...)");
  c.codec_threads = get<int>(j, "codec_threads", 0, path);
  MUGEN_CHECK(c.codec_threads >= 0 && c.codec_threads <= 64, path + ": codec_threads",
              "must be in 0..64, got " << c.codec_threads);
  c.codec_patience_s = get<double>(j, "codec_patience_s", c.codec_patience_s, path);
  MUGEN_CHECK(c.codec_patience_s >= 0 && c.codec_patience_s <= 0.5, path + ": codec_patience_s",
              "must be in [0, 0.5] so a crash loses at most a second, got " << c.codec_patience_s);
  if (j.contains("sync")) {
    const json& s = j["sync"];
    const std::string where = path + ": sync";
    MUGEN_CHECK(s.is_object(), where, "must be an object");
    const auto mode = get<std::string>(s, "mode", "software", where);
    MUGEN_CHECK(mode == "software" || mode == "hardware", where + ".mode",
                "must be \"software\" or \"hardware\", got \"" << mode << "\"");
    c.sync = mode == "software" ? SyncMode::kSoftware : SyncMode::kHardware;
    c.tolerance_s = get<double>(s, "tolerance_ms", 0, where) / 1000.0;
    MUGEN_CHECK(c.tolerance_s >= 0 && c.tolerance_s < 1.0 / c.fps, where + ".tolerance_ms",
                "must be below one frame period (" << 1000.0 / c.fps << " ms)");
  }
  if (j.contains("aravis")) {
    const json& a = j["aravis"];
    c.discovery = get<bool>(a, "discovery", true, path + ": aravis");
    c.interfaces = get<std::vector<std::string>>(a, "interfaces", {}, path + ": aravis");
  }
  MUGEN_CHECK(j.contains("cameras") && j["cameras"].is_array() && !j["cameras"].empty(), path,
              "needs a non-empty array \"cameras\"");
  std::set<std::string> names;
  for (size_t i = 0; i < j["cameras"].size(); ++i) {
    const json& cj = j["cameras"][i];
    const std::string where = path + ": cameras[" + std::to_string(i) + "]";
    MUGEN_CHECK(cj.is_object(), where, "must be an object");
    CameraConfig cc;
    cc.name = get<std::string>(cj, "name", "", where);
    MUGEN_CHECK(!cc.name.empty(), where + ".name", "is required");
    MUGEN_CHECK(names.insert(cc.name).second, where + ".name", "\"" << cc.name << "\" appears twice");
    cc.backend = get<std::string>(cj, "backend", "aravis", where);
    MUGEN_CHECK(cc.backend == "aravis" || cc.backend == "v4l2", where + ".backend",
                "must be \"aravis\" or \"v4l2\", got \"" << cc.backend << "\"");
    cc.serial = get<std::string>(cj, "serial", "", where);
    cc.address = get<std::string>(cj, "address", "", where);
    cc.device_id = get<std::string>(cj, "device_id", "", where);
    cc.device = get<std::string>(cj, "device", "", where);
    cc.interface_address = get<std::string>(cj, "interface_address", "", where);
    if (cc.backend == "aravis") {
      const int ways = !cc.serial.empty() + !cc.address.empty() + !cc.device_id.empty();
      MUGEN_CHECK(ways == 1, where, "an Aravis camera needs exactly one of serial, address, device_id");
      MUGEN_CHECK(c.discovery || cc.serial.empty(), where + ".serial",
                  "finding a camera by serial needs discovery; with \"discovery\": false name it by address");
    } else {
      MUGEN_CHECK(!cc.device.empty(), where + ".device", "a V4L2 camera needs a device path");
    }
    const auto pf = get<std::string>(cj, "pixel_format", cc.backend == "v4l2" ? "RGB8" : "Mono8", where);
    MUGEN_CHECK(parsePixelFormat(pf, &cc.pixel_format), where + ".pixel_format",
                "unknown pixel format \"" << pf << "\"");
    cc.v4l2_format = get<std::string>(cj, "v4l2_format", "YUYV", where);
    MUGEN_CHECK(cc.v4l2_format == "YUYV" || cc.v4l2_format == "MJPEG", where + ".v4l2_format",
                "must be \"YUYV\" or \"MJPEG\"");
    cc.width = get<int>(cj, "width", 0, where);
    cc.height = get<int>(cj, "height", 0, where);
    cc.offset_x = get<int>(cj, "offset_x", 0, where);
    cc.offset_y = get<int>(cj, "offset_y", 0, where);
    MUGEN_CHECK(cc.width >= 0 && cc.height >= 0 && cc.offset_x >= 0 && cc.offset_y >= 0, where,
                "region sizes and offsets must not be negative");
    cc.exposure_us = get<double>(cj, "exposure_us", 0, where);
    cc.gain_db = get<double>(cj, "gain_db", -1, where);
    cc.packet_size = get<int>(cj, "packet_size", 0, where);
    MUGEN_CHECK(cc.packet_size == 0 || (cc.packet_size >= 576 && cc.packet_size <= 65000),
                where + ".packet_size", "must be 0 (negotiate) or 576..65000, got " << cc.packet_size);
    const auto trig = get<std::string>(cj, "trigger", "software", where);
    if (trig == "software") cc.trigger = Trigger::kSoftware;
    else if (trig == "free") cc.trigger = Trigger::kFreeRun;
    else if (trig.rfind("Line", 0) == 0) { cc.trigger = Trigger::kLine; cc.trigger_line = trig; }
    else throw Error(where + ".trigger", "must be \"software\", \"free\" or a line (\"Line1\"), got \"" + trig + "\"");
    cc.buffers = get<int>(cj, "buffers", 16, where);
    MUGEN_CHECK(cc.buffers >= 2 && cc.buffers <= 1024, where + ".buffers", "must be 2..1024");
    cc.socket_buffer_bytes = get<int>(cj, "socket_buffer_bytes", 0, where);
    MUGEN_CHECK(cc.socket_buffer_bytes >= 0, where + ".socket_buffer_bytes", "must not be negative");
    cc.packet_socket = get<bool>(cj, "packet_socket", true, where);
    cc.realtime = c.realtime;
    cc.test_stamp = get<bool>(cj, "test_stamp", false, where);
    if (c.sync == SyncMode::kHardware)
      MUGEN_CHECK(cc.trigger != Trigger::kFreeRun, where + ".trigger",
                  "hardware sync matches frames in trigger order: the camera must be triggered");
    c.cameras.push_back(cc);
  }
  return c;
}

StudioConfig StudioConfig::load(const std::string& path) { return parse(readFileText(path), path); }

}  // namespace mugen::capture
