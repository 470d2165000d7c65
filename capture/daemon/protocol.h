// The daemon's control protocol: JSON lines over a Unix domain socket (mode 0660). A client
// sends one request object per line and gets one response object per line:
//   {"cmd": "cameras"}                    -> {"ok": true, "cameras": [...]}
//   {"cmd": "status"}                     -> {"ok": true, "status": {...}}
//   {"cmd": "background", "frames": N}    -> {"ok": true, "cameras": [{"name", "stored"}]}
//   {"cmd": "start", "take": "NAME"}      -> {"ok": true, "take": "TAKES_DIR/NAME"}
//   {"cmd": "stop"}                       -> {"ok": true, "take": {...take.json summary}}
// Failures: {"ok": false, "error": "<where>: <why>"}. docs/capture.md has the fields.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace mugen::capture::daemon {

constexpr const char* kDefaultSocket = "/run/mugen/capture.sock";
constexpr size_t kMaxLineBytes = 1 << 16;  // a request longer than this is refused

// Sends one request and returns the response; throws mugen::Error naming the socket.
nlohmann::json request(const std::string& socket_path, const nlohmann::json& req, double timeout_s = 120);

}  // namespace mugen::capture::daemon
