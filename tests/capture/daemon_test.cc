// The daemon and the record command as programs, with Aravis in-process fake cameras that stamp
// camera id and frame number into every image: control socket, background plates, start/stop,
// kill -9 mid-take then `recover`, and a write failure (RLIMIT_FSIZE) mid-take.
#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "capture/aravis/test_pattern.h"
#include "capture/daemon/protocol.h"
#include "core/error.h"
#include "core/fileio.h"
#include "core/take.h"
#include "tests/capture/netns.h"
#include "tests/capture/stamped_take.h"

using namespace mugen;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// codec: the studio's frame codec ("" = its default).
std::string writeStudio(const test::TempDir& tmp, int cameras, int w, int h, const std::string& codec = "") {
  json j = {{"name", "fake"},
            {"fps", 30},
            {"takes_dir", tmp.str("takes")},
            {"socket", tmp.str("capture.sock")},
            {"aravis", {{"discovery", false}, {"interfaces", {"Fake"}}}}};
  for (int i = 0; i < cameras; ++i)
    j["cameras"].push_back({{"name", "cam" + std::to_string(i)}, {"device_id", "Fake_1"}, {"width", w},
                            {"height", h}, {"test_stamp", true}, {"trigger", "free"}});
  if (!codec.empty()) j["codec"] = codec;
  const std::string path = tmp.str("studio.json");
  writeJsonAtomic(path, j);
  return path;
}

std::string captureBin() { return test::binDir() + "/capture/mugen-capture"; }

// What a take says about its losses, for a failure's message.
std::string takeLosses(const TakeReader& r, const std::string& log_path) {
  std::string s = "take " + r.info().status + ", incomplete sets:";
  for (uint32_t k : r.info().incomplete_sets) {  // appended piece by piece: GCC 12 warns
    s += ' ';                                     // falsely (-Wrestrict) on " " + to_string
    s += std::to_string(k);
  }
  for (const auto& c : r.info().cameras) s += "; " + c.name + " dropped " + std::to_string(c.dropped);
  if (!log_path.empty() && fs::exists(log_path)) s += "\ndaemon log:\n" + readFileText(log_path);
  return s;
}

// The take's sets: see stamped_take.h (a camera may be absent only where its fake skipped a tick).
void expectTakeIntact(const TakeReader& r, uint32_t sets_at_least, const std::string& log_path = "") {
  test::expectStampedTakeIntact(r, sets_at_least, takeLosses(r, log_path));
}

pid_t spawnDaemon(const std::string& studio, const std::string& log, rlim_t fsize_limit = RLIM_INFINITY) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (fsize_limit != RLIM_INFINITY) {
      const rlimit lim{fsize_limit, fsize_limit};
      ::setrlimit(RLIMIT_FSIZE, &lim);
    }
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    ::execl(captureBin().c_str(), "mugen-capture", "serve", "--config", studio.c_str(), nullptr);
    ::_exit(127);
  }
  return pid;
}

json call(const std::string& sock, const json& req) {
  json r = capture::daemon::request(sock, req, 60);
  EXPECT_TRUE(r.value("ok", false)) << req.dump() << " -> " << r.dump();
  return r;
}

}  // namespace

TEST(CaptureDaemon, ServesTakesAndSurvivesKill9WithRecover) {
  if (!test::enterPrivateNetns()) return;
  test::TempDir tmp;
  const std::string studio = writeStudio(tmp, 4, 320, 240);
  const std::string sock = tmp.str("capture.sock");
  pid_t pid = spawnDaemon(studio, tmp.str("daemon.log"));
  for (int i = 0; i < 200 && !fs::exists(sock); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  ASSERT_TRUE(fs::exists(sock)) << readFileText(tmp.str("daemon.log"));
  struct stat st {};
  ASSERT_EQ(::stat(sock.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0660u);

  const json cams = call(sock, {{"cmd", "cameras"}});
  ASSERT_EQ(cams["cameras"].size(), 4u);
  for (const auto& c : cams["cameras"]) EXPECT_TRUE(c["connected"].get<bool>()) << c.dump();
  // The command-line clients speak the same protocol.
  std::string out;
  ASSERT_EQ(test::runCommand(captureBin() + " background --frames 5 --socket " + sock, &out), 0) << out;
  EXPECT_NE(out.find("\"stored\": true"), std::string::npos) << out;
  EXPECT_NE(test::runCommand(captureBin() + " stop --socket " + sock, &out), 0);
  EXPECT_NE(out.find("no take is being recorded"), std::string::npos) << out;
  EXPECT_NE(capture::daemon::request(sock, {{"cmd", "start"}, {"take", "../escape"}}).value("ok", true), true);
  EXPECT_FALSE(capture::daemon::request(sock, {{"cmd", "nonsense"}}).value("ok", true));
  EXPECT_FALSE(capture::daemon::request(sock, {{"cmd", 5}}).value("ok", true));

  // A take started and stopped over the socket.
  ASSERT_EQ(test::runCommand(captureBin() + " start --take first --socket " + sock, &out), 0) << out;
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  const json status = call(sock, {{"cmd", "status"}});
  EXPECT_TRUE(status["status"]["recording"].get<bool>());
  EXPECT_GT(status["status"]["free_disk_bytes"].get<double>(), 0);
  EXPECT_GT(status["status"]["recording_minutes_left"].get<double>(), 0);
  for (const auto& c : status["status"]["cameras"]) EXPECT_NEAR(c["fps"].get<double>(), 30, 5) << c.dump();
  const json stopped = call(sock, {{"cmd", "stop"}});
  EXPECT_EQ(stopped["take"]["status"], "complete");
  {
    TakeReader r(tmp.str("takes/first"));
    EXPECT_EQ(r.info().status, "complete");
    expectTakeIntact(r, 30, tmp.str("daemon.log"));
    ASSERT_TRUE(r.background(0).has_value());
    EXPECT_EQ(r.background(0)->width, 320);
  }

  // A second take, killed with SIGKILL in the middle.
  call(sock, {{"cmd", "start"}, {"take", "killed"}});
  uint64_t written = 0;
  for (int i = 0; i < 200 && written < 75; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    written = call(sock, {{"cmd", "status"}})["status"]["sets_written"].get<uint64_t>();
  }
  ASSERT_GE(written, 75u);
  ::kill(pid, SIGKILL);
  int wst = 0;
  ::waitpid(pid, &wst, 0);
  ASSERT_TRUE(WIFSIGNALED(wst));
  const std::string take = tmp.str("takes/killed");
  EXPECT_THROW(TakeReader r(take), Error);
  ASSERT_EQ(test::runCommand(captureBin() + " recover " + take + " --report " + tmp.str("recover.json"), &out), 0) << out;
  const json rep = readJsonFile(tmp.str("recover.json"));
  EXPECT_GE(rep["frame_sets"].get<uint32_t>(), written);
  TakeReader r(take);
  EXPECT_EQ(r.info().status, "recovered");
  // Everything up to 1 s (30 sets) before the kill is there and correct.
  expectTakeIntact(r, static_cast<uint32_t>(written) - 30, tmp.str("daemon.log"));
  std::cout << "kill -9 after " << written << " sets reported; recovered " << r.frameCount() << " sets, "
            << rep["discarded_bytes"] << " torn bytes dropped\n";
}

TEST(CaptureRecord, WriteFailureEndsTheTakeCleanly) {
  if (!test::enterPrivateNetns()) return;
  test::TempDir tmp;
  // Raw frames, so that the file-size limit below is reached after a known number of them (the
  // stamp pattern compresses to almost nothing).
  const std::string studio = writeStudio(tmp, 2, 320, 240, "raw");
  const std::string take = tmp.str("take");
  std::string out;
  // 6000 blocks of 512 bytes (sh) per file: each camera file holds about 39 frames of 76.8 kB.
  const int rc = test::runCommand("ulimit -f 6000; exec " + captureBin() + " record --config " + studio +
                                      " --frames 300 --out " + take + " --report " + tmp.str("r.json"),
                                  &out);
  EXPECT_EQ(rc, 1) << out;
  EXPECT_NE(out.find("mugen-capture: error: " + take), std::string::npos) << out;
  EXPECT_NE(out.find("File too large"), std::string::npos) << out;
  TakeReader r(take);
  EXPECT_EQ(r.info().status, "aborted");
  EXPECT_NE(r.info().error.find("write failed: File too large"), std::string::npos) << r.info().error;
  EXPECT_NE(r.info().error.find("camera cam"), std::string::npos) << r.info().error;
  expectTakeIntact(r, 30);
  EXPECT_LT(r.frameCount(), 45u);
  const json rep = readJsonFile(tmp.str("r.json"));
  EXPECT_EQ(rep["status"], "aborted");
}

TEST(CaptureRecord, BadConfigAndMissingCameraGiveClearErrors) {
  if (!test::enterPrivateNetns()) return;
  test::TempDir tmp;
  std::string out;
  writeFileAtomic(tmp.str("bad.json"), "{\"cameras\": [{\"name\": \"a\", \"pixel_format\": \"Mono9\", \"device_id\": \"x\"}]}");
  EXPECT_EQ(test::runCommand(captureBin() + " record --config " + tmp.str("bad.json") + " --frames 3 --out " + tmp.str("t"), &out), 1);
  EXPECT_NE(out.find("cameras[0].pixel_format"), std::string::npos) << out;
  json j = {{"fps", 30}, {"aravis", {{"discovery", false}}},
            {"cameras", {{{"name", "gone"}, {"address", "127.0.0.99"}}}}};
  writeJsonAtomic(tmp.str("gone.json"), j);
  EXPECT_EQ(test::runCommand(captureBin() + " record --config " + tmp.str("gone.json") + " --frames 3 --out " + tmp.str("t"), &out), 1);
  EXPECT_NE(out.find("camera gone (127.0.0.99)"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(tmp.str("t/take.json")));
}

// The same through the daemon: the take ends by itself, status names the error, the client's
// stop says the take was aborted, and everything written before stays readable.
TEST(CaptureDaemon, WriteFailureEndsTheTakeAndStatusShowsTheError) {
  if (!test::enterPrivateNetns()) return;
  test::TempDir tmp;
  const std::string studio = writeStudio(tmp, 2, 320, 240, "raw");  // raw frames, as above
  const std::string sock = tmp.str("capture.sock");
  // 3 MB per file: about 39 frames of 76.8 kB per camera.
  const pid_t pid = spawnDaemon(studio, tmp.str("daemon.log"), 3'000'000);
  for (int i = 0; i < 200 && !fs::exists(sock); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  ASSERT_TRUE(fs::exists(sock)) << readFileText(tmp.str("daemon.log"));
  call(sock, {{"cmd", "start"}, {"take", "full"}});
  json st;
  for (int i = 0; i < 200; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    st = call(sock, {{"cmd", "status"}})["status"];
    if (!st["recording"].get<bool>()) break;
  }
  EXPECT_FALSE(st["recording"].get<bool>()) << st.dump();
  EXPECT_NE(st["error"].get<std::string>().find("File too large"), std::string::npos) << st.dump();
  EXPECT_NE(st["error"].get<std::string>().find("camera cam"), std::string::npos) << st.dump();
  EXPECT_EQ(st["last_take"]["status"], "aborted") << st.dump();
  const json stopped = call(sock, {{"cmd", "stop"}});
  EXPECT_EQ(stopped["take"]["status"], "aborted") << stopped.dump();
  ::kill(pid, SIGTERM);
  int wst = 0;
  ::waitpid(pid, &wst, 0);
  EXPECT_TRUE(WIFEXITED(wst) && WEXITSTATUS(wst) == 0) << readFileText(tmp.str("daemon.log"));
  TakeReader r(tmp.str("takes/full"));
  EXPECT_EQ(r.info().status, "aborted");
  EXPECT_NE(r.info().error.find("write failed: File too large"), std::string::npos) << r.info().error;
  expectTakeIntact(r, 30, tmp.str("daemon.log"));
  EXPECT_LT(r.frameCount(), 45u);
}
