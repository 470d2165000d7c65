// take.json: TakeInfo to and from JSON (docs/formats.md, "Take"). The reader names the file and
// field of every defect.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "core/take.h"

namespace mugen::take_detail {

nlohmann::json infoToJson(const TakeInfo& info);
TakeInfo infoFromJson(const nlohmann::json& j, const std::string& path);
std::string nowIso8601();  // the current UTC time, "2026-12-24T01:43:28Z"

}  // namespace mugen::take_detail
