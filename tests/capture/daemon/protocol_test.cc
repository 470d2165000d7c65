// The control protocol's parser on the requests a careless or hostile client sends: every one is
// refused with a clear error, and the error reply is one line of valid JSON.
#include "capture/daemon/protocol.h"

#include <gtest/gtest.h>

#include <random>

#include "core/error.h"
#include "core/utf8.h"

using namespace mugen;
using namespace mugen::capture::daemon;
using nlohmann::json;

namespace {

// The error parseRequest gives for `line`, checked to make a valid one-line reply.
std::string refusal(const std::string& line) {
  try {
    parseRequest(line);
  } catch (const Error& e) {
    const std::string reply = errorLine(e.what());
    EXPECT_EQ(reply.find('\n'), reply.size() - 1);
    const json j = json::parse(reply);
    EXPECT_FALSE(j["ok"].get<bool>());
    return j["error"];
  }
  ADD_FAILURE() << "accepted: " << printableUtf8(line);
  return {};
}

}  // namespace

TEST(DaemonProtocol, ParsesTheFiveCommands) {
  EXPECT_EQ(parseRequest(R"({"cmd": "status"})").cmd, "status");
  EXPECT_EQ(parseRequest(R"({"cmd": "cameras"})").cmd, "cameras");
  EXPECT_EQ(parseRequest(R"({"cmd": "start", "take": "t1"})").take, "t1");
  EXPECT_EQ(parseRequest(R"({"cmd": "stop"})").take, "");
  EXPECT_EQ(parseRequest(R"({"cmd": "stop", "take": "t1"})").take, "t1");
  EXPECT_EQ(parseRequest(R"({"cmd": "background"})").frames, 30);
  EXPECT_EQ(parseRequest(R"({"cmd": "background", "frames": 5})").frames, 5);
  EXPECT_TRUE(changesState("stop") && changesState("start") && changesState("background"));
  EXPECT_FALSE(changesState("status") || changesState("cameras"));
}

// The request that once killed the daemon: its parse error quoted the byte 0xA1, and the reply
// carrying that message could not be serialised.
TEST(DaemonProtocol, InvalidUtf8IsRefusedWithAValidReply) {
  const std::string line = "{\"cmd\": \"\xA1\"}";
  const std::string why = refusal(line);
  EXPECT_NE(why.find("not valid UTF-8"), std::string::npos) << why;
  EXPECT_NE(why.find("\\xA1"), std::string::npos) << why;
  EXPECT_NE(refusal("{\"cmd\": \"start\", \"take\": \"\xFF\xFE\"}").find("UTF-8"), std::string::npos);
  EXPECT_NE(refusal("\xC0\xAF").find("UTF-8"), std::string::npos);
}

TEST(DaemonProtocol, WrongFieldsAreNamed) {
  EXPECT_NE(refusal(R"({"cmd": "background", "frames": "x"})").find("frames: must be an integer"), std::string::npos);
  EXPECT_NE(refusal(R"({"cmd": "background", "frames": 0})").find("1..1000"), std::string::npos);
  EXPECT_NE(refusal(R"({"cmd": "background", "frames": 1e300})").find("frames"), std::string::npos);
  EXPECT_NE(refusal(R"({"cmd": "start", "take": 5})").find("take: must be a string"), std::string::npos);
  EXPECT_NE(refusal(R"({"cmd": "start"})").find("\"take\" is missing"), std::string::npos);
  EXPECT_NE(refusal(R"({"cmd": 5})").find("cmd: must be a string"), std::string::npos);
  EXPECT_NE(refusal(R"({"cmd": "format-disk"})").find("unknown command"), std::string::npos);
  EXPECT_NE(refusal("[1, 2]").find("must be a JSON object"), std::string::npos);
  EXPECT_NE(refusal("{\"cmd\": \"sta").find("is not JSON"), std::string::npos);
  EXPECT_NE(refusal(std::string(100000, '[') + std::string(100000, ']')).find("JSON object"), std::string::npos);
  EXPECT_NE(refusal(std::string(100000, '[')).find("is not JSON"), std::string::npos);
}

TEST(DaemonProtocol, RandomBytesGiveValidReplies) {
  std::mt19937 rng(11);
  const std::string seed = R"({"cmd": "start", "take": "a-b_c.1", "frames": 10})";
  for (int i = 0; i < 5000; ++i) {
    std::string line = seed;
    for (int k = 0; k < 1 + static_cast<int>(rng() % 4); ++k) line[rng() % line.size()] = static_cast<char>(rng());
    try {
      parseRequest(line);
    } catch (const Error& e) {
      const std::string reply = errorLine(e.what());
      ASSERT_TRUE(json::accept(reply)) << printableUtf8(line);
    }
  }
}
