// The capture benchmark: 8 fake GigE Vision cameras (in this process, stamped pixels) at
// 1024x768, 30 fps, software trigger, recorded by the daemon (a child process) for 60 s.
// Reports dropped frames (goal 0), incomplete sets, the daemon's CPU use, write throughput, and
// the frame codec's ratio (frame files / raw payload) and raw-fallback frames.
// Compression: MUGEN_BENCH_CODEC (the studio's "codec", default its default), MUGEN_BENCH_CODEC_THREADS
// ("codec_threads"), MUGEN_BENCH_CONTENT=photo (the fakes send Panoptic photographs in grey with
// sensor-like noise, 8 noise variants per camera, instead of the stamp pattern, which compresses
// to almost nothing), MUGEN_BENCH_SQUEEZE=N (N busy-loop processes at ordinary priority compete
// for the processors during the take: the CPU squeeze under which the raw fallback must keep
// every set).
// Environment: MUGEN_BENCH_SECONDS (60), MUGEN_BENCH_WIDTH (1024), MUGEN_BENCH_HEIGHT (768),
// MUGEN_BENCH_CAMERAS (8), MUGEN_BENCH_SYNC (hardware = trigger order, or software),
// MUGEN_BENCH_DIR (where the take goes; default the temporary folder, i.e. the real disk),
// MUGEN_BENCH_KEEP=1 (keep the take and the daemon's log there, to inspect missing sets).
// Runs itself inside a private network namespace (unshare -n). The host is shared: the load
// average before and after is reported with the numbers.
#include <benchmark/benchmark.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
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

// Photo content for the fakes: camera i shows Panoptic camera i+1's frame 30 in grey, scaled to
// the sensor, with one of 8 precomputed noise variants per frame (a fill is a copy).
struct PhotoPattern {
  std::vector<std::vector<uint8_t>> variants;
  std::atomic<uint64_t> next{0};
};

void photoFill(ArvBuffer* buffer, void* data, guint32, guint32, ArvPixelFormat) {
  auto* p = static_cast<PhotoPattern*>(data);
  size_t size = 0;
  auto* dst = static_cast<uint8_t*>(const_cast<void*>(arv_buffer_get_data(buffer, &size)));
  const size_t bytes = static_cast<size_t>(arv_buffer_get_image_width(buffer)) * arv_buffer_get_image_height(buffer);
  const auto& v = p->variants[p->next.fetch_add(1) % p->variants.size()];
  if (dst && bytes == v.size()) std::memcpy(dst, v.data(), bytes);
}

bool installPhotos(test::FakeGigeCameras& fakes, int n, int w, int h, std::vector<std::unique_ptr<PhotoPattern>>* keep) {
  const fs::path dir = fs::path(MUGEN_SHARED_DATA) / "panoptic-basketball" / "images";
  for (int i = 0; i < n; ++i) {
    cv::Mat g = cv::imread((dir / std::to_string(i + 1) / "000030.jpg").string(), cv::IMREAD_GRAYSCALE);
    if (g.empty()) return false;
    cv::resize(g, g, cv::Size(w, h), 0, 0, cv::INTER_LINEAR);
    auto p = std::make_unique<PhotoPattern>();
    std::mt19937 rng(static_cast<uint32_t>(i));
    std::normal_distribution<float> noise(0.f, 1.5f);
    for (int k = 0; k < 8; ++k) {
      std::vector<uint8_t> v(static_cast<size_t>(w) * h);
      for (size_t q = 0; q < v.size(); ++q)
        v[q] = static_cast<uint8_t>(std::clamp(g.data[q] + noise(rng), 0.f, 255.f) + 0.5f);
      p->variants.push_back(std::move(v));
    }
    arv_fake_camera_set_fill_pattern(fakes.fake(i), photoFill, p.get());
    keep->push_back(std::move(p));
  }
  return true;
}

std::vector<pid_t> startSqueeze(int n) {
  std::vector<pid_t> pids;
  for (int i = 0; i < n; ++i) {
    const pid_t pid = ::fork();
    if (pid == 0) {
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);  // never outlives the benchmark
      volatile uint64_t x = 0;
      for (;;) x = x + 1;
    }
    pids.push_back(pid);
  }
  return pids;
}

void stopSqueeze(const std::vector<pid_t>& pids) {
  for (pid_t p : pids) ::kill(p, SIGKILL);
  for (pid_t p : pids) ::waitpid(p, nullptr, 0);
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
    std::vector<std::unique_ptr<PhotoPattern>> photos;
    const char* content = std::getenv("MUGEN_BENCH_CONTENT");
    if (content && std::string(content) == "photo" && !installPhotos(fakes, n, w, h, &photos)) {
      state.SkipWithError("MUGEN_BENCH_CONTENT=photo needs ../shared/data/panoptic-basketball");
      break;
    }
    const std::string sock = (dir / "capture.sock").string();
    auto studio = test::fakeGigeStudio(n, w, h, 30, (dir / "takes").string(), sock,
                                       std::getenv("MUGEN_BENCH_SYNC") ? std::getenv("MUGEN_BENCH_SYNC") : "hardware");
    if (const char* c = std::getenv("MUGEN_BENCH_CODEC")) studio["codec"] = c;
    if (const char* c = std::getenv("MUGEN_BENCH_CODEC_THREADS")) studio["codec_threads"] = std::atoi(c);
    writeJsonAtomic((dir / "studio.json").string(), studio);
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
    const std::vector<pid_t> squeeze = startSqueeze(envInt("MUGEN_BENCH_SQUEEZE", 0));
    const double load0 = loadAverage1();
    const double cpu0 = cpuSeconds(pid), self0 = cpuSeconds(::getpid());
    const auto t0 = std::chrono::steady_clock::now();
    std::this_thread::sleep_for(std::chrono::seconds(seconds));
    const double cpu1 = cpuSeconds(pid), self1 = cpuSeconds(::getpid());
    const double load1 = loadAverage1();
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const auto status = capture::daemon::request(sock, {{"cmd", "status"}}, 60);
    stopSqueeze(squeeze);
    const auto t_stop = std::chrono::steady_clock::now();
    capture::daemon::request(sock, {{"cmd", "stop"}}, 600);
    const double stop_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_stop).count();
    ::kill(pid, SIGTERM);
    int wst = 0;
    ::waitpid(pid, &wst, 0);
    TakeReader r((dir / "takes" / "bench").string());
    uint64_t dropped = 0, frames = 0, bytes = 0, raw = 0;
    for (const auto& c : r.info().cameras) {
      dropped += c.dropped + c.incomplete;
      frames += c.frames_recorded;
      bytes += fs::file_size(dir / "takes" / "bench" / "frames" / (c.name + ".frames"));
      raw += c.frames_recorded * static_cast<uint64_t>(c.width) * c.height * bytesPerPixel(c.format);
    }
    state.counters["frame_files_per_raw_percent"] = raw ? 100.0 * static_cast<double>(bytes) / static_cast<double>(raw) : 0;
    state.counters["raw_fallback_frames"] = static_cast<double>(r.info().rawFallbackFrames());
    state.counters["squeeze_processes"] = static_cast<double>(squeeze.size());
    std::cout << "codec " << r.info().codec << ", daemon codec status: " << status["status"].value("codec", nlohmann::json()).dump()
              << "\n";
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
    if (std::getenv("MUGEN_BENCH_KEEP"))
      std::cout << "kept " << dir.string() << "\n";
    else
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
