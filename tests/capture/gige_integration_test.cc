// The GigE capture bar: inside a private network namespace, 8 fake GigE Vision cameras on
// 127.0.0.11-18 (this process; each stamps its id and frame number into every image); the
// daemon (a child process) records a 10 s take at 1024x768, 30 fps, software trigger, frames
// matched by timestamp; every set must be complete, nothing dropped, and every recorded pixel
// what its camera sent.
// Environment: MUGEN_GIGE_WIDTH / MUGEN_GIGE_HEIGHT / MUGEN_GIGE_SECONDS (size, length),
// MUGEN_GIGE_SYNC=hardware (default: trigger order) or software (timestamps). docs/capture.md
// gives the measured numbers.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include "capture/daemon/protocol.h"
#include "core/fileio.h"
#include "core/error.h"
#include "core/take.h"
#include "tests/capture/fake_gige.h"
#include "tests/capture/netns.h"

using namespace mugen;
namespace fs = std::filesystem;

namespace {

using test::cpuSeconds;
using test::envInt;

// CPU seconds per thread name (threads of one name summed) of process `pid`.
std::map<std::string, double> threadCpu(pid_t pid) {
  std::map<std::string, double> out;
  std::error_code ec;
  for (const auto& t : fs::directory_iterator("/proc/" + std::to_string(pid) + "/task", ec)) {
    std::ifstream in(t.path() / "stat");
    std::string s((std::istreambuf_iterator<char>(in)), {});
    const auto open = s.find('('), close = s.rfind(')');
    if (open == std::string::npos || close == std::string::npos) continue;
    std::string name = s.substr(open + 1, close - open - 1);
    // Per-camera threads are summed: "rx-cam3" counts as "rx-*".
    if (const auto dash = name.find('-'); dash != std::string::npos) name = name.substr(0, dash) + "-*";
    out[name] += test::statCpuSeconds(s.substr(close + 2));
  }
  return out;
}

std::string cpuDiff(const std::map<std::string, double>& a, const std::map<std::string, double>& b, double wall) {
  std::ostringstream o;
  for (const auto& [name, t] : b) {
    const auto it = a.find(name);
    const double d = t - (it == a.end() ? 0.0 : it->second);
    if (d > 0.005 * wall) o << " " << name << " " << static_cast<int>(100 * d / wall + 0.5) << "%";
  }
  return o.str();
}

std::string loadAverage() {
  std::ifstream in("/proc/loadavg");
  std::string a, b, c;
  in >> a >> b >> c;
  return a + " " + b + " " + c;
}
}  // namespace

TEST(CaptureGigEIntegration, EightCamerasSoftwareTriggerEverySetCompleteAndExact) {
  constexpr int kCams = 8;
  if (!test::enterPrivateNetns(test::fakeGigeSetup(kCams))) return;
  const int w = envInt("MUGEN_GIGE_WIDTH", 1024), h = envInt("MUGEN_GIGE_HEIGHT", 768);
  const int seconds = envInt("MUGEN_GIGE_SECONDS", 10);
  const char* sync_env = std::getenv("MUGEN_GIGE_SYNC");
  const std::string sync = sync_env ? sync_env : "hardware";
  test::TempDir tmp;
  test::FakeGigeCameras fakes(kCams);
  const std::string sock = tmp.str("capture.sock");
  writeJsonAtomic(tmp.str("studio.json"), test::fakeGigeStudio(kCams, w, h, 30, tmp.str("takes"), sock, sync));
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int fd = ::open(tmp.str("daemon.log").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    const std::string bin = test::binDir() + "/capture/mugen-capture";
    ::execl(bin.c_str(), "mugen-capture", "serve", "--config", tmp.str("studio.json").c_str(), nullptr);
    ::_exit(127);
  }
  // Whatever happens below, the daemon does not outlive the test and its log is shown on failure.
  struct Reaper {
    pid_t pid;
    std::string log;
    ~Reaper() {
      int st = 0;
      if (::waitpid(pid, &st, WNOHANG) == 0) {
        ::kill(pid, SIGKILL);
        ::waitpid(pid, &st, 0);
      }
      if (::testing::Test::HasFailure()) std::cout << "daemon log:\n" << readFileText(log) << "\n";
    }
  } reaper{pid, tmp.str("daemon.log")};
  for (int i = 0; i < 300 && !fs::exists(sock); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  ASSERT_TRUE(fs::exists(sock));
  auto call = [&](const nlohmann::json& req) {
    nlohmann::json r;
    try {
      r = capture::daemon::request(sock, req, 30);
    } catch (const Error& e) {
      ADD_FAILURE() << req.dump() << ": " << e.what();
      return r;
    }
    EXPECT_TRUE(r.value("ok", false)) << req.dump() << " -> " << r.dump();
    return r;
  };
  const auto cams = call({{"cmd", "cameras"}});
  for (const auto& c : cams["cameras"]) ASSERT_TRUE(c["connected"].get<bool>()) << c.dump();
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // streams settle
  const std::string load_before = loadAverage();
  call({{"cmd", "start"}, {"take", "gige"}});
  const double cpu0 = cpuSeconds(pid);
  const auto daemon0 = threadCpu(pid), self0 = threadCpu(::getpid());
  const auto t0 = std::chrono::steady_clock::now();
  std::this_thread::sleep_for(std::chrono::seconds(seconds));
  const auto status = call({{"cmd", "status"}});
  const double cpu1 = cpuSeconds(pid);
  const auto daemon1 = threadCpu(pid), self1 = threadCpu(::getpid());
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto t_stop = std::chrono::steady_clock::now();
  const auto stop = call({{"cmd", "stop"}});
  const double stop_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_stop).count();
  ::kill(pid, SIGTERM);
  int wst = 0;
  ::waitpid(pid, &wst, 0);
  EXPECT_TRUE(WIFEXITED(wst) && WEXITSTATUS(wst) == 0)
      << (WIFSIGNALED(wst) ? "killed by signal " + std::to_string(WTERMSIG(wst)) : "exit " + std::to_string(WEXITSTATUS(wst)));
  std::cout << "status at the end: " << status.dump() << "\n";
  ASSERT_FALSE(::testing::Test::HasFailure());

  TakeReader r(tmp.str("takes/gige"));
  EXPECT_EQ(r.info().status, "complete") << r.info().error;
  EXPECT_GE(r.frameCount(), static_cast<uint32_t>(30 * seconds - 15));
  uint64_t dropped = 0;
  std::string per_camera;
  for (const auto& c : r.info().cameras) {
    dropped += c.dropped;
    per_camera += " " + c.name + ":" + std::to_string(c.dropped) + "/" + std::to_string(c.incomplete);
  }
  std::cout << w << "x" << h << ", " << seconds << " s, sync " << sync << ", fake cameras at "
            << fakes.priority() << " priority, load " << load_before << " -> " << loadAverage() << ": "
            << r.frameCount() << " sets, " << r.info().incomplete_sets.size() << " incomplete" << [&] {
                 std::string l;
                 for (size_t k = 0; k < r.info().incomplete_sets.size() && k < 8; ++k)
                   l += (k ? "," : " (") + std::to_string(r.info().incomplete_sets[k]);
                 return l.empty() ? l : l + ")";
               }() << ", " << dropped
            << " frames dropped (per camera dropped/missing:" << per_camera << "), daemon CPU "
            << 100.0 * (cpu1 - cpu0) / wall << "% of one core, stop answered in " << stop_s << " s\n"
            << "CPU per thread during the take (% of one core): daemon" << cpuDiff(daemon0, daemon1, wall)
            << "; fake cameras' process" << cpuDiff(self0, self1, wall) << "\n";
  // Every set complete, nothing dropped.
  EXPECT_EQ(r.info().incomplete_sets.size(), 0u);
  EXPECT_EQ(r.info().dropped_sets, 0u);
  EXPECT_EQ(dropped, 0u);
  // Nothing may ever be shifted or wrong: asserted image by image, always.
  std::vector<int64_t> offset(kCams, -1);
  size_t checked = 0;
  for (uint32_t s = 0; s < r.frameCount(); ++s) {
    const auto set = r.readSet(s);
    for (int c = 0; c < kCams; ++c) {
      if (!set[c]) continue;  // counted above
      capture::aravis::Stamp st;
      ASSERT_EQ(capture::aravis::checkStamped(*set[c], &st), "") << "set " << s << " camera " << c;
      ASSERT_EQ(st.camera, static_cast<uint32_t>(c)) << "set " << s;
      if (offset[c] < 0) offset[c] = static_cast<int64_t>(st.frame) - s;
      ASSERT_EQ(static_cast<int64_t>(st.frame), offset[c] + s) << "set " << s << " camera " << c;
      ++checked;
    }
  }
  std::cout << checked << " images checked byte by byte\n";
}
