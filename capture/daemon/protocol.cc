#include "capture/daemon/protocol.h"

#include "core/error.h"
#include "core/utf8.h"

using nlohmann::json;

namespace mugen::capture::daemon {

namespace {

const char* const kCommands = "cameras, status, monitor, background, start, stop";

std::string fieldString(const json& req, const char* key, bool required) {
  const auto it = req.find(key);
  if (it == req.end()) {
    MUGEN_CHECK(!required, "request", "\"" << key << "\" is missing");
    return {};
  }
  MUGEN_CHECK(it->is_string(), std::string("request: ") + key, "must be a string, got " << it->type_name());
  return it->get<std::string>();
}

}  // namespace

Request parseRequest(std::string_view line) {
  // nlohmann's parse error quotes the bytes it read: invalid UTF-8 is named here instead.
  MUGEN_CHECK(isValidUtf8(line), "request", "is not valid UTF-8: " << printableUtf8(line.substr(0, 200)));
  json req;
  try {
    req = json::parse(line);
  } catch (const json::exception& e) {
    throw Error("request", std::string("is not JSON: ") + e.what());
  }
  MUGEN_CHECK(req.is_object(), "request", "must be a JSON object, got " << req.type_name());
  Request r;
  r.cmd = fieldString(req, "cmd", true);
  if (r.cmd == "start") {
    r.take = fieldString(req, "take", true);
  } else if (r.cmd == "stop") {
    r.take = fieldString(req, "take", false);
  } else if (r.cmd == "background") {
    const auto it = req.find("frames");
    if (it != req.end()) {
      MUGEN_CHECK(it->is_number_integer(), "request: frames", "must be an integer, got " << it->dump());
      const auto n = it->get<long long>();
      MUGEN_CHECK(n >= 1 && n <= kMaxBackgroundFrames, "request: frames",
                  "must be in 1.." << kMaxBackgroundFrames << ", got " << n);
      r.frames = static_cast<int>(n);
    }
  } else if (r.cmd != "cameras" && r.cmd != "status" && r.cmd != "monitor") {
    throw Error("request", "unknown command \"" + r.cmd.substr(0, 200) + "\" (" + kCommands + ")");
  }
  return r;
}

bool changesState(const std::string& cmd) { return cmd == "start" || cmd == "stop" || cmd == "background"; }

std::string replyLine(const json& reply) { return dumpJson(reply) + "\n"; }

std::string errorLine(std::string_view why) {
  return replyLine({{"ok", false}, {"error", printableUtf8(why)}});
}

}  // namespace mugen::capture::daemon
