// The monitor beside a recording daemon: inside a private network namespace, fake GigE cameras
// (this process) film a ring-rig studio, first empty (the daemon's background plates) and then
// with a bright sphere in it; the daemon records a take while `mugen-capture monitor --headless`
// runs beside it. The monitor must write its tiles and hull pictures and carve the sphere, and
// the take must lose nothing.
// Environment (tools/monitor-bench.sh runs the bar's size): MUGEN_MONITOR_CAMERAS (4),
// MUGEN_MONITOR_WIDTH / _HEIGHT (640x480), MUGEN_MONITOR_SECONDS (4), MUGEN_MONITOR_VOXEL (0.02),
// MUGEN_MONITOR_RATE (15), MUGEN_MONITOR_PNG_EVERY (10), MUGEN_MONITOR_FOLLOW (below), and
// MUGEN_MONITOR_BIN_DIR (programs from another build tree, to measure a baseline side by side).
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <thread>

#include "capture/daemon/protocol.h"
#include "core/error.h"
#include "core/fileio.h"
#include "core/take.h"
#include "tests/capture/fake_gige.h"
#include "tests/capture/monitor/sphere_scene.h"
#include "tests/capture/netns.h"

using namespace mugen;
namespace fs = std::filesystem;

namespace {

// What a fake camera shows: the empty studio or the studio with the sphere.
struct Scene {
  const Image* empty;
  const Image* sphere;
  const std::atomic<bool>* show_sphere;
};

void fillScene(ArvBuffer* buffer, void* data, guint32, guint32, ArvPixelFormat) {
  const auto* s = static_cast<const Scene*>(data);
  size_t size = 0;
  auto* p = static_cast<uint8_t*>(const_cast<void*>(arv_buffer_get_data(buffer, &size)));
  const size_t bytes = static_cast<size_t>(arv_buffer_get_image_width(buffer)) * arv_buffer_get_image_height(buffer);
  const Image& img = s->show_sphere->load() ? *s->sphere : *s->empty;
  if (p && bytes == img.data.size()) std::memcpy(p, img.data.data(), bytes);
}

pid_t spawn(const std::vector<std::string>& args, const std::string& log) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  return pid;
}

// Kills a child left running when the test ends early, and shows its log on failure.
struct Child {
  pid_t pid;
  std::string log;
  ~Child() {
    int st = 0;
    if (pid > 0 && ::waitpid(pid, &st, WNOHANG) == 0) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &st, 0);
    }
    if (::testing::Test::HasFailure() && fs::exists(log)) std::cout << log << ":\n" << readFileText(log) << "\n";
  }
};

std::string loadAverage() {
  std::ifstream in("/proc/loadavg");
  std::string a, b, c;
  in >> a >> b >> c;
  return a + " " + b + " " + c;
}

double envDouble(const char* name, double fallback) {
  const char* v = std::getenv(name);
  return v ? std::atof(v) : fallback;
}

std::string programDir() {
  const char* v = std::getenv("MUGEN_MONITOR_BIN_DIR");
  return v ? v : test::binDir();
}

// With MUGEN_MONITOR_FOLLOW=VOXEL (tools/follow-bench.sh): `mugen-preprocess reconstruct
// --follow` reconstructs the take as it is recorded; waits for it after the take's end (at most
// MUGEN_MONITOR_FOLLOW_WAIT s, 900; then stops it with SIGTERM) and prints its follow report.
struct Follower {
  std::unique_ptr<Child> child;
  std::string report;
  void start(const std::string& take, const std::string& dir) {
    const char* voxel = std::getenv("MUGEN_MONITOR_FOLLOW");
    if (!voxel) return;
    report = dir + "/follow.json";
    // A camera may miss the take's first set (docs/capture.md): such frames are skipped.
    writeJsonAtomic(dir + "/reconstruct.json", {{"on_error", "skip"}});
    child = std::make_unique<Child>(Child{-1, dir + "/follow.log"});
    child->pid = spawn({programDir() + "/preprocess/mugen-preprocess", "reconstruct", take, "--follow", "--out",
                        dir + "/follow.clip", "--voxel-size", voxel, "--config", dir + "/reconstruct.json",
                        "--report", report},
                       child->log);
  }
  void finish() {
    if (!child) return;
    const double wait = envDouble("MUGEN_MONITOR_FOLLOW_WAIT", 900);
    int st = 0;
    for (double t = 0; t < wait && ::waitpid(child->pid, &st, WNOHANG) == 0; t += 0.5)
      std::this_thread::sleep_for(std::chrono::milliseconds(500));
    if (::waitpid(child->pid, &st, WNOHANG) == 0) {
      // Told to stop, it finishes the frames in flight and reports how far it got (exit 1).
      std::cout << "follower still running after " << wait << " s: stopping it\n";
      ::kill(child->pid, SIGTERM);
      for (double t = 0; t < 120 && ::waitpid(child->pid, &st, WNOHANG) == 0; t += 0.5)
        std::this_thread::sleep_for(std::chrono::milliseconds(500));
      if (::waitpid(child->pid, &st, WNOHANG) == 0) return;  // Child kills it
      child->pid = -1;
      const std::string log = readFileText(child->log);
      std::cout << "follower's log, its end: " << log.substr(log.size() - std::min<size_t>(log.size(), 600)) << "\n";
      EXPECT_TRUE(WIFEXITED(st) && WEXITSTATUS(st) == 1) << log;
    } else {
      child->pid = -1;
      EXPECT_TRUE(WIFEXITED(st) && WEXITSTATUS(st) == 0) << readFileText(child->log);
    }
    if (fs::exists(report)) std::cout << "follow: " << nlohmann::json::parse(readFileText(report))["follow"].dump() << "\n";
  }
};

}  // namespace

TEST(CaptureMonitor, HeadlessBesideATakeShowsTilesAndTheHullAndTheTakeLosesNothing) {
  const int cams = test::envInt("MUGEN_MONITOR_CAMERAS", 4);
  if (!test::enterPrivateNetns(test::fakeGigeSetup(cams))) return;
  const int w = test::envInt("MUGEN_MONITOR_WIDTH", 640), h = test::envInt("MUGEN_MONITOR_HEIGHT", 480);
  const double seconds = envDouble("MUGEN_MONITOR_SECONDS", 4), voxel = envDouble("MUGEN_MONITOR_VOXEL", 0.02);
  const double rate = envDouble("MUGEN_MONITOR_RATE", 15);
  const int png_every = test::envInt("MUGEN_MONITOR_PNG_EVERY", 10);
  test::TempDir tmp;
  const test::SphereScene scene = test::makeSphereScene(cams, w, h);
  scene.rig.save(tmp.str("rig.json"));
  std::atomic<bool> show_sphere{false};
  test::FakeGigeCameras fakes(cams);
  std::vector<Scene> fills(cams);
  for (int i = 0; i < cams; ++i) {
    fills[i] = {&scene.empty[i], &scene.with_sphere[i], &show_sphere};
    arv_fake_camera_set_fill_pattern(fakes.fake(i), fillScene, &fills[i]);
  }
  const std::string sock = tmp.str("capture.sock");
  auto studio = test::fakeGigeStudio(cams, w, h, 30, tmp.str("takes"), sock);
  studio["rig"] = tmp.str("rig.json");
  for (int i = 0; i < cams; ++i) studio["cameras"][i]["name"] = scene.rig.cameras[i].name;
  writeJsonAtomic(tmp.str("studio.json"), studio);
  const std::string bin = programDir() + "/capture/mugen-capture";
  Child daemon{spawn({bin, "serve", "--config", tmp.str("studio.json")}, tmp.str("daemon.log")), tmp.str("daemon.log")};
  for (int i = 0; i < 300 && !fs::exists(sock); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  ASSERT_TRUE(fs::exists(sock));
  auto call = [&](const nlohmann::json& req) {
    nlohmann::json r;
    try {
      r = capture::daemon::request(sock, req, 60);
    } catch (const Error& e) {
      ADD_FAILURE() << req.dump() << ": " << e.what();
      return r;
    }
    EXPECT_TRUE(r.value("ok", false)) << req.dump() << " -> " << r.dump();
    return r;
  };
  const nlohmann::json cameras = call({{"cmd", "cameras"}});  // kept: the loop reads into it
  for (const auto& c : cameras["cameras"]) ASSERT_TRUE(c["connected"].get<bool>()) << c.dump();
  call({{"cmd", "background"}, {"frames", 5}});
  show_sphere = true;
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the fakes' pictures change
  const std::string load_before = loadAverage();
  call({{"cmd", "start"}, {"take", "mon"}});
  Follower follower;
  follower.start(tmp.str("takes/mon"), tmp.str());
  const double cpu0 = test::cpuSeconds(daemon.pid);
  const auto t0 = std::chrono::steady_clock::now();
  Child monitor{spawn({bin, "monitor", "--socket", sock, "--headless", "--out", tmp.str("monitor"), "--png-every", std::to_string(png_every),
                       "--seconds", std::to_string(seconds), "--voxel", std::to_string(voxel), "--rate",
                       std::to_string(rate), "--report", tmp.str("monitor.json")},
                      tmp.str("monitor.log")),
                tmp.str("monitor.log")};
  int mst = 0;
  ::waitpid(monitor.pid, &mst, 0);
  monitor.pid = -1;
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double cpu1 = test::cpuSeconds(daemon.pid);
  const auto stop = call({{"cmd", "stop"}});
  follower.finish();
  ::kill(daemon.pid, SIGTERM);
  int dst = 0;
  ::waitpid(daemon.pid, &dst, 0);
  daemon.pid = -1;
  EXPECT_TRUE(WIFEXITED(mst) && WEXITSTATUS(mst) == 0) << "monitor: " << readFileText(tmp.str("monitor.log"));
  EXPECT_TRUE(WIFEXITED(dst) && WEXITSTATUS(dst) == 0);
  ASSERT_FALSE(::testing::Test::HasFailure());

  // The take: every frame there.
  TakeReader take(tmp.str("takes/mon"));
  uint64_t dropped = 0;
  for (const auto& c : take.info().cameras) dropped += c.dropped;
  EXPECT_EQ(take.info().status, "complete");
  EXPECT_EQ(take.info().dropped_sets, 0u);
  EXPECT_EQ(dropped, 0u);
  EXPECT_GE(take.frameCount(), static_cast<uint32_t>(30 * seconds - 15));

  // The monitor: pictures written, every camera seen with its plate and silhouette, the sphere carved.
  const auto rep = nlohmann::json::parse(readFileText(tmp.str("monitor.json")));
  std::cout << cams << " cameras " << w << "x" << h << ", " << voxel << " m voxels, " << seconds << " s, load "
            << load_before << " -> " << loadAverage() << ": take " << take.frameCount() << " sets, "
            << take.info().incomplete_sets.size() << " incomplete, " << dropped << " frames dropped; daemon CPU "
            << 100 * (cpu1 - cpu0) / wall << "% of one core; monitor " << rep["hull_updates"] << " hull updates, "
            << rep["hull_updates_per_s"] << "/s, " << rep["cpu_ms_per_update"] << " ms of processor time per update, ms per update " << rep["ms_per_update"].dump() << ", hull "
            << rep["hull"].dump() << "\n";
  EXPECT_GT(rep["hull_updates"].get<int>(), 5);
  for (const auto& c : rep["cameras"]) {
    EXPECT_GT(c["frames_seen"].get<int>(), 0) << c.dump();
    EXPECT_TRUE(c["has_plate"].get<bool>()) << c.dump();
    EXPECT_GT(c["silhouette_share"].get<double>(), 0.01) << c.dump();
    for (const auto& warning : c["warnings"])  // the scene is well exposed and sharp
      for (const char* bad : {"clipped", "dark", "soft focus", "no background plate"})
        EXPECT_EQ(warning.get<std::string>().find(bad), std::string::npos) << c.dump();
  }
  const double sphere_voxels = 4.0 / 3 * M_PI * std::pow(scene.radius, 3) / std::pow(voxel, 3);
  EXPECT_GT(rep["hull"]["occupied"].get<double>(), 0.8 * sphere_voxels);
  EXPECT_LT(rep["hull"]["occupied"].get<double>(), 3.0 * sphere_voxels);
  for (int a = 0; a < 3; ++a) {
    EXPECT_LT(rep["hull"]["bounds"]["min"][a].get<double>(), scene.centre[a]);
    EXPECT_GT(rep["hull"]["bounds"]["max"][a].get<double>(), scene.centre[a]);
  }
  char first[32];
  std::snprintf(first, sizeof first, "%06d.png", png_every);
  for (const std::string& name : {std::string("monitor-last.png"), std::string("hull-last.png"),
                                 "monitor-" + std::string(first), "hull-" + std::string(first)}) {
    const cv::Mat img = cv::imread(tmp.str("monitor/") + name);
    ASSERT_FALSE(img.empty()) << name;
    EXPECT_GT(img.cols, 300) << name;
  }
  // The hull picture shows the sphere: bright grey pixels (the edges are blue, the floor dark).
  const cv::Mat hull = cv::imread(tmp.str("monitor/hull-last.png"));
  int grey = 0;
  for (int y = 0; y < hull.rows; ++y)
    for (int x = 0; x < hull.cols; ++x) {
      const cv::Vec3b p = hull.at<cv::Vec3b>(y, x);
      grey += p[2] > 90 && std::abs(p[2] - p[0]) < 20;
    }
  EXPECT_GT(grey, 1000);
  (void)stop;
}
