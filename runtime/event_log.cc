#include "runtime/event_log.h"

#include <cerrno>
#include <cstring>

#include "core/error.h"
#include "core/utf8.h"

namespace mugen::runtime {

EventLog::EventLog(const std::string& path) {
  f_ = std::fopen(path.c_str(), "w");
  if (!f_) throw Error(path, std::string("cannot create the event log: ") + std::strerror(errno));
}

EventLog::~EventLog() {
  if (f_) std::fclose(f_);
}

void EventLog::write(double t, const std::string& type, nlohmann::json fields) {
  std::lock_guard lock(mutex_);
  ++count_;
  if (!f_) return;
  if (!fields.is_object()) fields = nlohmann::json::object();
  fields["t"] = t;
  fields["event"] = type;
  const std::string line = dumpJson(fields) + "\n";  // clip names come from files
  std::fwrite(line.data(), 1, line.size(), f_);
  std::fflush(f_);
}

}  // namespace mugen::runtime
