#include "runtime/input/replay.h"

#include <fstream>
#include <nlohmann/json.hpp>

#include "core/error.h"

namespace mugen::runtime::input {

namespace {

std::string toHex(const std::vector<uint8_t>& b) {
  static const char* d = "0123456789abcdef";
  std::string s(b.size() * 2, '0');
  for (size_t i = 0; i < b.size(); ++i) {
    s[2 * i] = d[b[i] >> 4];
    s[2 * i + 1] = d[b[i] & 15];
  }
  return s;
}

int hexDigit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

std::string headerLine(DeviceKind device) {
  return nlohmann::json{{"format", "mugen-input"}, {"version", 1}, {"device", deviceKindName(device)}}.dump() + "\n";
}

std::string reportLine(const TimedReport& r) {
  return nlohmann::json{{"t", r.t_s}, {"hex", toHex(r.bytes)}}.dump() + "\n";
}

}  // namespace

Recording readRecording(const std::string& path) {
  std::ifstream in(path);
  MUGEN_CHECK(in.good(), path, "cannot open the input recording");
  Recording rec;
  std::string line;
  size_t n = 0;
  bool header = false;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty()) continue;
    const std::string where = path + ":" + std::to_string(n);
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(line);
    } catch (const nlohmann::json::exception& e) {
      throw Error(where, std::string("not a JSON line: ") + e.what());
    }
    MUGEN_CHECK(j.is_object(), where, "expected a JSON object");
    if (!header) {
      // Compared as JSON values: a field of another type is a mismatch, not a type_error.
      MUGEN_CHECK(j.contains("format") && j["format"] == "mugen-input", where,
                  "not a mugen input recording (the first line needs \"format\": \"mugen-input\")");
      MUGEN_CHECK(j.contains("version") && j["version"] == 1, where, "unsupported recording version");
      MUGEN_CHECK(j.contains("device") && j["device"].is_string(), where, "the header names no device");
      rec.device = parseDeviceKind(j["device"].get<std::string>());
      header = true;
      continue;
    }
    MUGEN_CHECK(j.contains("t") && j["t"].is_number() && j.contains("hex") && j["hex"].is_string(), where,
                "a report line needs \"t\" (number) and \"hex\" (string)");
    TimedReport r;
    r.t_s = j["t"].get<double>();
    MUGEN_CHECK(std::isfinite(r.t_s) && r.t_s >= 0, where, "time " << r.t_s << " is not a time");
    MUGEN_CHECK(rec.reports.empty() || r.t_s >= rec.reports.back().t_s, where,
                "time goes backwards (" << r.t_s << " after " << rec.reports.back().t_s << ")");
    const std::string hex = j["hex"].get<std::string>();
    MUGEN_CHECK(hex.size() % 2 == 0 && hex.size() <= 2 * 4096, where, "bad report length " << hex.size() / 2.0);
    for (size_t i = 0; i < hex.size(); i += 2) {
      const int hi = hexDigit(hex[i]), lo = hexDigit(hex[i + 1]);
      MUGEN_CHECK(hi >= 0 && lo >= 0, where, "not a hex digit at character " << i);
      r.bytes.push_back(static_cast<uint8_t>(hi * 16 + lo));
    }
    rec.reports.push_back(std::move(r));
  }
  MUGEN_CHECK(header, path, "empty input recording (no header line)");
  return rec;
}

void writeRecording(const std::string& path, const Recording& r) {
  RecordingWriter w(path, r.device);
  for (const TimedReport& t : r.reports) w.append(t);
  w.commit();
}

RecordingWriter::RecordingWriter(const std::string& path, DeviceKind device) : file_(path) {
  const std::string h = headerLine(device);
  file_.write(h.data(), h.size());
}

void RecordingWriter::append(const TimedReport& r) {
  const std::string l = reportLine(r);
  file_.write(l.data(), l.size());
  ++count_;
}

void RecordingWriter::commit() { file_.commit(); }

ReplaySource::ReplaySource(Recording rec, double start_s) : rec_(std::move(rec)), start_s_(start_s) {}

void ReplaySource::poll(double now_s, std::vector<TimedReport>& out) {
  while (next_ < rec_.reports.size() && rec_.reports[next_].t_s + start_s_ <= now_s) {
    TimedReport r = rec_.reports[next_++];
    r.t_s += start_s_;
    out.push_back(std::move(r));
  }
}

}  // namespace mugen::runtime::input
