// The daemon's control protocol: JSON lines over a Unix domain socket (mode 0660, the studio
// config's socket_group). A client sends one request object per line and gets one response
// object per line:
//   {"cmd": "cameras"}                    -> {"ok": true, "cameras": [...]}
//   {"cmd": "status"}                     -> {"ok": true, "status": {...}}
//   {"cmd": "monitor"}                    -> {"ok": true, "feed": "/SHM-NAME", "rig": "PATH", "fps": F}
//   {"cmd": "background", "frames": N}    -> {"ok": true, "cameras": [{"name", "stored"}]}
//   {"cmd": "start", "take": "NAME"}      -> {"ok": true, "take": "TAKES_DIR/NAME"}
//   {"cmd": "stop" [, "take": "NAME"]}    -> {"ok": true, "take": {...take.json summary}}
// Failures: {"ok": false, "error": "<where>: <why>"}. docs/capture.md has the fields.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

namespace mugen::capture::daemon {

constexpr const char* kDefaultSocket = "/run/mugen/capture.sock";
constexpr size_t kMaxLineBytes = 1 << 16;  // a request longer than this is refused
constexpr int kMaxBackgroundFrames = 1000;

// One request line, parsed and checked: `cmd` is a known command and its fields have their types
// (start: "take" a string; stop: "take" optional string; background: "frames" 1..1000).
struct Request {
  std::string cmd;
  std::string take;  // start, stop
  int frames = 30;   // background
};

// Throws mugen::Error ("request", why) for anything else; the message is valid UTF-8 whatever the
// line holds, so it can always be sent back.
Request parseRequest(std::string_view line);

// Commands that change what the daemon does (start, stop, background); the others only read.
bool changesState(const std::string& cmd);

// A reply as one line: valid JSON and UTF-8 whatever its strings hold, ending in '\n'.
std::string replyLine(const nlohmann::json& reply);
std::string errorLine(std::string_view why);

// Sends one request and returns the response; throws mugen::Error naming the socket.
nlohmann::json request(const std::string& socket_path, const nlohmann::json& req, double timeout_s = 120);

}  // namespace mugen::capture::daemon
