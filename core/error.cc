#include "core/error.h"

#include "core/utf8.h"

namespace mugen {

// Where and why often echo input (a name, a path, a parser's last bytes): kept valid UTF-8 so that
// a message can always go into a JSON reply or report.
Error::Error(std::string where, std::string why)
    : std::runtime_error(where.empty() ? printableUtf8(why) : printableUtf8(where) + ": " + printableUtf8(why)),
      where_(printableUtf8(where)),
      why_(printableUtf8(why)) {}

std::string atOffset(const std::string& file, unsigned long long offset) {
  return file + " at offset " + std::to_string(offset);
}

}  // namespace mugen
