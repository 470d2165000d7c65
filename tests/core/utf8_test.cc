// Echoed input stays valid UTF-8: the checker agrees with nlohmann-json's, bad bytes become \xNN,
// and errors and JSON written from any bytes can be read back.
#include "core/utf8.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <random>

#include "core/error.h"
#include "core/fileio.h"
#include "tests/support/test_support.h"

using namespace mugen;

TEST(Utf8, ValidTextIsKeptAndBadBytesAreEscaped) {
  EXPECT_TRUE(isValidUtf8("cam03 \xC3\xA9t\xC3\xA9 \xE2\x82\xAC \xF0\x9F\x8E\xA5"));
  EXPECT_EQ(printableUtf8("caf\xC3\xA9"), "caf\xC3\xA9");
  EXPECT_EQ(printableUtf8("{\"cmd\": \"\xA1\"}"), "{\"cmd\": \"\\xA1\"}");
  // Overlong, surrogate, past U+10FFFF, truncated: each byte escaped, the rest kept.
  EXPECT_EQ(printableUtf8("a\xC0\xAFz"), "a\\xC0\\xAFz");
  EXPECT_EQ(printableUtf8("\xED\xA0\x80"), "\\xED\\xA0\\x80");
  EXPECT_EQ(printableUtf8("\xF4\x90\x80\x80"), "\\xF4\\x90\\x80\\x80");
  EXPECT_EQ(printableUtf8("x\xE2\x82"), "x\\xE2\\x82");
}

TEST(Utf8, AgreesWithTheJsonLibraryOnRandomBytes) {
  std::mt19937 rng(7);
  for (int i = 0; i < 20000; ++i) {
    std::string s(1 + rng() % 6, '\0');
    for (auto& c : s) c = static_cast<char>(rng() % 2 ? 0x80 + rng() % 0x80 : rng() % 0x100);
    bool json_ok = true;
    try {
      (void)nlohmann::json(s).dump();
    } catch (const nlohmann::json::type_error&) {
      json_ok = false;
    }
    ASSERT_EQ(isValidUtf8(s), json_ok) << printableUtf8(s);
    const std::string p = printableUtf8(s);
    ASSERT_TRUE(isValidUtf8(p));
    ASSERT_NO_THROW((void)nlohmann::json(p).dump());
  }
}

TEST(Utf8, ErrorsAndJsonWrittenFromInvalidBytesReadBack) {
  const Error e("take \xFF\xFE", "camera \"\xA1\" is unknown");
  EXPECT_EQ(std::string(e.what()), "take \\xFF\\xFE: camera \"\\xA1\" is unknown");
  EXPECT_TRUE(isValidUtf8(e.where()) && isValidUtf8(e.why()));
  // A report naming a path given on a command line.
  test::TempDir tmp;
  const std::string path = tmp.str("r.json");
  writeJsonAtomic(path, {{"take", "/takes/\xA1\xA2"}, {"error", e.what()}});
  const auto j = readJsonFile(path);
  EXPECT_EQ(j["take"], "/takes/\xEF\xBF\xBD\xEF\xBF\xBD");  // U+FFFD for each bad byte
  EXPECT_EQ(j["error"], e.what());
  EXPECT_EQ(dumpJson(nlohmann::json("\xA1")), "\"\xEF\xBF\xBD\"");
}
