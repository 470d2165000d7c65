// Issue 4's capture benchmark: 8 fake GigE Vision cameras (in this process, stamped pixels) at
// 1024x768, 30 fps, software trigger, recorded by the daemon (a child process) for 60 s.
// Reports dropped frames (goal 0), incomplete sets, the daemon's CPU use and write throughput.
// Environment: MUGEN_BENCH_SECONDS (60), MUGEN_BENCH_WIDTH (1024), MUGEN_BENCH_HEIGHT (768),
// MUGEN_BENCH_CAMERAS (8), MUGEN_BENCH_SYNC (hardware = trigger order, or software),
// MUGEN_BENCH_DIR (where the take goes; default the temporary folder, i.e. the real disk).
// Runs itself inside a private network namespace (unshare -n). The host is shared: the load
// average before and after is reported with the numbers.
#include <benchmark/benchmark.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <thread>

#include "capture/daemon/protocol.h"
#include "core/fileio.h"
#include "core/take.h"
#include "tests/capture/fake_gige.h"

namespace fs = std::filesystem;
using namespace mugen;

namespace {

using test::cpuSeconds;
using test::envInt;

double loadAverage1() {
  std::ifstream in("/proc/loadavg");
  double l = 0;
  in >> l;
  return l;
}

void BM_CaptureFakeGigE(benchmark::State& state) {
  const int n = envInt("MUGEN_BENCH_CAMERAS", 8), w = envInt("MUGEN_BENCH_WIDTH", 1024),
            h = envInt("MUGEN_BENCH_HEIGHT", 768), seconds = envInt("MUGEN_BENCH_SECONDS", 60);
  const fs::path self = fs::read_symlink("/proc/self/exe");
  const std::string bin = (self.parent_path().parent_path().parent_path() / "capture" / "mugen-capture").string();
  for (auto _ : state) {
    const char* base = std::getenv("MUGEN_BENCH_DIR");
    const fs::path dir = (base ? fs::path(base) : fs::temp_directory_path()) / ("mugen-capture-bench-" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    test::FakeGigeCameras fakes(n);
    const std::string sock = (dir / "capture.sock").string();
    writeJsonAtomic((dir / "studio.json").string(), test::fakeGigeStudio(n, w, h, 30, (dir / "takes").string(), sock,
                                                                   std::getenv("MUGEN_BENCH_SYNC") ? std::getenv("MUGEN_BENCH_SYNC") : "hardware"));
    const pid_t pid = ::fork();
    if (pid == 0) {
      const int fd = ::open((dir / "daemon.log").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(fd, 1);
      ::dup2(fd, 2);
      ::execl(bin.c_str(), "mugen-capture", "serve", "--config", (dir / "studio.json").c_str(), nullptr);
      ::_exit(127);
    }
    for (int i = 0; i < 300 && !fs::exists(sock); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    if (!fs::exists(sock)) {
      state.SkipWithError("the daemon did not start");
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    capture::daemon::request(sock, {{"cmd", "start"}, {"take", "bench"}});
    const double load0 = loadAverage1();
    const double cpu0 = cpuSeconds(pid), self0 = cpuSeconds(::getpid());
    const auto t0 = std::chrono::steady_clock::now();
    std::this_thread::sleep_for(std::chrono::seconds(seconds));
    const double cpu1 = cpuSeconds(pid), self1 = cpuSeconds(::getpid());
    const double load1 = loadAverage1();
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const auto status = capture::daemon::request(sock, {{"cmd", "status"}}, 60);
    const auto t_stop = std::chrono::steady_clock::now();
    capture::daemon::request(sock, {{"cmd", "stop"}}, 600);
    const double stop_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_stop).count();
    ::kill(pid, SIGTERM);
    int wst = 0;
    ::waitpid(pid, &wst, 0);
    TakeReader r((dir / "takes" / "bench").string());
    uint64_t dropped = 0, frames = 0, bytes = 0;
    for (const auto& c : r.info().cameras) {
      dropped += c.dropped + c.incomplete;
      frames += c.frames_recorded;
      bytes += fs::file_size(dir / "takes" / "bench" / "frames" / (c.name + ".frames"));
    }
    state.counters["sets"] = r.frameCount();
    state.counters["sets_expected"] = 30.0 * wall;
    state.counters["frames"] = static_cast<double>(frames);
    state.counters["frames_missing"] = static_cast<double>(dropped);
    state.counters["incomplete_sets"] = static_cast<double>(r.info().incomplete_sets.size());
    state.counters["daemon_cpu_percent"] = 100.0 * (cpu1 - cpu0) / wall;
    state.counters["fake_cameras_cpu_percent"] = 100.0 * (self1 - self0) / wall;
    state.counters["load_before"] = load0;
    state.counters["load_after"] = load1;
    state.counters["write_queue_MB_at_end"] = status["status"].value("write_queue_bytes", 0.0) / 1e6;
    state.counters["stop_s"] = stop_s;
    std::string per_camera;
    for (const auto& c : r.info().cameras)
      per_camera += " " + c.name + ":" + std::to_string(c.dropped) + "/" + std::to_string(c.incomplete);
    std::cout << "per camera dropped/missing:" << per_camera << "\n";
    state.counters["write_MBps"] = bytes / wall / 1e6;
    state.SetIterationTime(wall);
    fs::remove_all(dir);
  }
}
BENCHMARK(BM_CaptureFakeGigE)->Iterations(1)->UseManualTime()->Unit(benchmark::kSecond);

}  // namespace

int main(int argc, char** argv) {
  if (!std::getenv("MUGEN_IN_NETNS")) {
    // Aravis broadcasts are forbidden on shared networks: run again in a private namespace.
    std::string cmd = "unshare -n sh -c 'ip link set lo up && " + test::fakeGigeSetup(envInt("MUGEN_BENCH_CAMERAS", 8)) +
                      " && MUGEN_IN_NETNS=1 exec " + fs::read_symlink("/proc/self/exe").string();
    for (int i = 1; i < argc; ++i) cmd += std::string(" ") + argv[i];
    cmd += "'";
    const int rc = std::system(cmd.c_str());
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : 1;
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
