// Fake GigE Vision cameras in the calling process (Aravis ArvGvFakeCamera), one per loopback
// address 127.0.0.11.., each stamping its index and frame number into every image
// (capture/aravis/test_pattern.h). Run inside a private network namespace where those
// addresses exist. Shared by the GigE integration test and the capture benchmark.
#pragma once

#include <arv.h>

#include <nlohmann/json.hpp>
#include <sys/types.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "capture/aravis/test_pattern.h"
#include "capture/camera/thread_priority.h"

namespace mugen::test {

// An integer from the environment (the tests' and benchmark's size knobs), or `fallback`.
inline int envInt(const char* name, int fallback) {
  const char* v = std::getenv(name);
  return v ? std::atoi(v) : fallback;
}

// Processor seconds (user + system) in a /proc stat line's fields after the command name
// (field 3 on): utime and stime are fields 14 and 15, in clock ticks.
inline double statCpuSeconds(const std::string& fields_from_3) {
  std::istringstream rest(fields_from_3);
  std::string f;
  unsigned long long utime = 0, stime = 0;
  for (int i = 3; i <= 15; ++i) {
    rest >> f;
    if (i == 14) utime = std::stoull(f);
    if (i == 15) stime = std::stoull(f);
  }
  return static_cast<double>(utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));
}

// Processor seconds (user + system) process `pid` has used so far; 0 once it is gone.
inline double cpuSeconds(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string s((std::istreambuf_iterator<char>(in)), {});
  if (s.empty()) return 0;
  return statCpuSeconds(s.substr(s.rfind(')') + 2));
}

inline std::string fakeGigeAddress(int i) { return "127.0.0." + std::to_string(11 + i); }

// `ip` commands that give loopback the cameras' addresses (for enterPrivateNetns).
inline std::string fakeGigeSetup(int n) {
  std::string s;
  for (int i = 0; i < n; ++i) s += std::string(i ? " && " : "") + "ip addr add " + fakeGigeAddress(i) + "/8 dev lo";
  return s;
}

class FakeGigeCameras {
 public:
  // A real camera has its own processor; these share the host's with the daemon under test.
  // Their threads (which inherit the creating thread's scheduling) therefore run at raised
  // priority where permitted, so that a busy host delays them no more than hardware would be.
  explicit FakeGigeCameras(int n) {
    // MUGEN_FAKE_PRIORITY=normal leaves them at the host's ordinary priority (to compare).
    const char* pe = std::getenv("MUGEN_FAKE_PRIORITY");
    priority_ = pe && std::string(pe) == "normal" ? "normal" : capture::raiseThisThread(30);
    struct Lower {
      ~Lower() { capture::lowerThisThread(); }
    } lower;
    for (int i = 0; i < n; ++i) {
      const std::string serial = "MUGEN" + std::to_string(i);
      ArvGvFakeCamera* cam = arv_gv_fake_camera_new(fakeGigeAddress(i).c_str(), serial.c_str());
      if (!cam || !arv_gv_fake_camera_is_running(cam))
        throw std::runtime_error("fake GigE camera on " + fakeGigeAddress(i) + " did not start");
      ArvFakeCamera* fake = arv_gv_fake_camera_get_fake_camera(cam);
      capture::aravis::installStampPattern(fake, static_cast<uint32_t>(i));
      // The fake looks for a latched software trigger once per "trigger period" and spins
      // (polls with a zero timeout) through the last millisecond of each: at 1 kHz all eight
      // fakes spin all the time and starve the host. 60 Hz looks twice per 30 fps frame, so no
      // trigger is overwritten by the next one, answers within 17 ms, and spins 6% of the time.
      arv_fake_camera_set_trigger_frequency(fake, 60.0);
      cams_.push_back(cam);
    }
  }
  ~FakeGigeCameras() {
    for (auto* c : cams_) g_object_unref(c);
  }
  FakeGigeCameras(const FakeGigeCameras&) = delete;
  FakeGigeCameras& operator=(const FakeGigeCameras&) = delete;
  const std::string& priority() const { return priority_; }
  // Camera i's ArvFakeCamera (to install another fill pattern).
  ArvFakeCamera* fake(int i) const { return arv_gv_fake_camera_get_fake_camera(cams_.at(static_cast<size_t>(i))); }

 private:
  std::vector<ArvGvFakeCamera*> cams_;
  std::string priority_;
};

// A studio of n GigE cameras named by address (no discovery), software-triggered.
// sync "hardware": frames matched in trigger order (the software trigger is the trigger);
// "software": matched by timestamp.
inline nlohmann::json fakeGigeStudio(int n, int w, int h, double fps, const std::string& takes,
                                     const std::string& socket, const std::string& sync = "hardware") {
  nlohmann::json j = {{"name", "fake-gige"}, {"fps", fps}, {"takes_dir", takes}, {"socket", socket},
                      {"aravis", {{"discovery", false}}}, {"sync", {{"mode", sync}}}};
  // Timestamp matching: MUGEN_GIGE_TOLERANCE_MS overrides the default window (0.7 periods).
  if (const char* t = std::getenv("MUGEN_GIGE_TOLERANCE_MS")) j["sync"]["tolerance_ms"] = std::atof(t);
  for (int i = 0; i < n; ++i)
    j["cameras"].push_back({{"name", "cam" + std::to_string(i + 1)}, {"address", fakeGigeAddress(i)},
                            {"width", w}, {"height", h}, {"pixel_format", "Mono8"},
                            {"packet_size", 8000}, {"trigger", "software"}, {"buffers", 32},
                            {"packet_socket", !std::getenv("MUGEN_GIGE_NO_PACKET_SOCKET")},
                            {"exposure_us", 1000}, {"gain_db", 0}});
  return j;
}

}  // namespace mugen::test
