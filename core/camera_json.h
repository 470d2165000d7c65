// One camera as JSON, the schema of rig.json's "cameras" entries (docs/formats.md): name,
// serial, width, height, fx, fy, cx, cy, distortion {k1, k2, p1, p2, k3} and cam_from_world
// {rotation (3 rows), translation}. Every writer of a camera (rig.json, calibration reports)
// goes through here.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "core/camera.h"
#include "core/json_fields.h"

namespace mugen {

nlohmann::json distortionToJson(const Distortion& d);  // {"k1", "k2", "p1", "p2", "k3"}
// The object form, or the array [k1, k2, p1, p2, k3] that older calibration reports wrote.
Distortion distortionFromJson(const JsonFields& f, const nlohmann::json& d, const std::string& path);

nlohmann::json cameraToJson(const Camera& c);
// `path` is the camera's JSON path in the file ("cameras[3]"), for errors.
Camera cameraFromJson(const JsonFields& f, const nlohmann::json& j, const std::string& path);

}  // namespace mugen
