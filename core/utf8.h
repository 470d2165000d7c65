// Text that a program echoes from its input (names, paths, fields, a parser's "last read" bytes)
// may hold any bytes; what it writes as JSON or shows a person must be valid UTF-8.
#pragma once

#include <nlohmann/json_fwd.hpp>
#include <string>
#include <string_view>

namespace mugen {

// True when `s` is well-formed UTF-8 (no overlong forms, surrogates or code points past U+10FFFF).
bool isValidUtf8(std::string_view s);

// `s` with every byte that is not part of a well-formed UTF-8 sequence written as the four
// characters \xNN; valid text comes back unchanged.
std::string printableUtf8(std::string_view s);

// j.dump(indent), with any invalid UTF-8 left in a string replaced by U+FFFD instead of throwing.
std::string dumpJson(const nlohmann::json& j, int indent = -1);

}  // namespace mugen
