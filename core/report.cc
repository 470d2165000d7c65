#include "core/report.h"

#include "core/fileio.h"

namespace mugen {

void writeReport(const std::string& path, const nlohmann::json& report) {
  if (path.empty()) return;
  writeJsonAtomic(path, report);
}

}  // namespace mugen
