#include "core/error.h"

namespace mugen {

Error::Error(std::string where, std::string why)
    : std::runtime_error(where.empty() ? why : where + ": " + why),
      where_(std::move(where)),
      why_(std::move(why)) {}

std::string atOffset(const std::string& file, unsigned long long offset) {
  return file + " at offset " + std::to_string(offset);
}

}  // namespace mugen
