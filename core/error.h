// The one error type every boundary of mugen throws: what went wrong, where (file and offset,
// device serial, frame index, config field) and why. Programs print
// "mugen-<tool>: error: <where>: <why>" and exit non-zero.
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace mugen {

class Error : public std::runtime_error {
 public:
  Error(std::string where, std::string why);

  const std::string& where() const { return where_; }
  const std::string& why() const { return why_; }

 private:
  std::string where_;
  std::string why_;
};

// "file.clip@offset 1234", "camera cam03", "frame 17": builds the where-part.
std::string atOffset(const std::string& file, unsigned long long offset);

// Throws Error(where, why) unless cond holds. `why` is only built on failure.
#define MUGEN_CHECK(cond, where, why_stream)                  \
  do {                                                        \
    if (!(cond)) {                                            \
      std::ostringstream mugen_check_os_;                     \
      mugen_check_os_ << why_stream;                          \
      throw ::mugen::Error((where), mugen_check_os_.str());   \
    }                                                         \
  } while (0)

}  // namespace mugen
