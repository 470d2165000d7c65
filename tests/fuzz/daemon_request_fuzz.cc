// The capture daemon's control-socket requests: one line as a client sends it. Every refusal
// becomes a reply that is one line of valid JSON.
#include <nlohmann/json.hpp>

#include "capture/daemon/protocol.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace mugen::capture::daemon;
  const std::string line(reinterpret_cast<const char*>(data), size);
  std::string reply;
  try {
    const Request r = parseRequest(line);
    reply = replyLine({{"ok", true}, {"cmd", r.cmd}, {"take", r.take}, {"frames", r.frames}});
  } catch (const mugen::Error& e) {
    mugen::fuzz::checkRefusal(e);
    reply = errorLine(e.what());
  }
  if (reply.find('\n') != reply.size() - 1) std::abort();
  (void)nlohmann::json::parse(reply);  // throws, and so crashes, on an invalid reply
  return 0;
}
