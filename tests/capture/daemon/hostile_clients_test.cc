// The daemon against hostile local clients while a take records from stamped Aravis fake
// cameras: invalid UTF-8, garbage, huge and half-sent lines, 100 clients at once, clients that
// never read, and users outside the socket's group. The daemon answers or cuts off each one, no
// one outside the group can stop the take, and the take ends complete with no dropped set.
#include <fcntl.h>
#include <grp.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <random>
#include <thread>

#include "capture/camera/camera.h"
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

constexpr gid_t kNobody = 65534;

std::string writeStudio(const test::TempDir& tmp, const std::string& group) {
  json j = {{"name", "hostile"},
            {"fps", 30},
            {"takes_dir", tmp.str("takes")},
            {"socket", tmp.str("capture.sock")},
            {"socket_group", group},
            {"aravis", {{"discovery", false}, {"interfaces", {"Fake"}}}}};
  for (int i = 0; i < 2; ++i)
    j["cameras"].push_back({{"name", "cam" + std::to_string(i)}, {"device_id", "Fake_1"}, {"width", 320},
                            {"height", 240}, {"test_stamp", true}, {"trigger", "free"}});
  const std::string path = tmp.str("studio.json");
  writeJsonAtomic(path, j);
  return path;
}

pid_t spawnDaemon(const std::string& studio, const std::string& log) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    const std::string bin = test::binDir() + "/capture/mugen-capture";
    ::execl(bin.c_str(), "mugen-capture", "serve", "--config", studio.c_str(), nullptr);
    ::_exit(127);
  }
  return pid;
}

// A raw connection: sends bytes as given and reads reply lines.
class Raw {
 public:
  explicit Raw(const std::string& path) {
    fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::strncpy(a.sun_path, path.c_str(), sizeof a.sun_path - 1);
    connected_ = ::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
    errno_ = errno;
  }
  ~Raw() { ::close(fd_); }
  bool connected() const { return connected_; }
  int connectErrno() const { return errno_; }
  // False when the daemon closed the connection before everything was sent.
  bool send(const std::string& bytes) {
    size_t off = 0;
    while (off < bytes.size()) {
      const ssize_t w = ::send(fd_, bytes.data() + off, bytes.size() - off, MSG_NOSIGNAL);
      if (w <= 0) return false;
      off += static_cast<size_t>(w);
    }
    return true;
  }
  void shutWrite() { ::shutdown(fd_, SHUT_WR); }
  // The next reply line, or "" on end of stream or after timeout_s.
  std::string line(double timeout_s = 10) {
    const double end = capture::steadySeconds() + timeout_s;
    size_t nl;
    while ((nl = buf_.find('\n')) == std::string::npos) {
      pollfd p{fd_, POLLIN, 0};
      const double left = end - capture::steadySeconds();
      if (left <= 0 || ::poll(&p, 1, static_cast<int>(left * 1000) + 1) <= 0) return {};
      char chunk[4096];
      const ssize_t n = ::recv(fd_, chunk, sizeof chunk, 0);
      if (n <= 0) return {};
      buf_.append(chunk, static_cast<size_t>(n));
    }
    std::string out = buf_.substr(0, nl);
    buf_.erase(0, nl + 1);
    return out;
  }
  json reply(double timeout_s = 10) {
    const std::string l = line(timeout_s);
    EXPECT_FALSE(l.empty()) << "no reply";
    return l.empty() ? json{{"ok", false}, {"error", "no reply"}} : json::parse(l);
  }
  // True when the daemon has closed its side (read gives end of stream within timeout_s).
  bool closedByDaemon(double timeout_s = 10) {
    for (std::string l; !(l = line(timeout_s)).empty();) {
    }
    char c;
    return ::recv(fd_, &c, 1, MSG_DONTWAIT) == 0;
  }

 private:
  int fd_ = -1;
  bool connected_ = false;
  int errno_ = 0;
  std::string buf_;
};

const std::string kStatus = "{\"cmd\": \"status\"}\n";

// In a child that drops to uid nobody (with `groups` as its supplementary groups): sends `req`
// and exits 0 when the reply says ok, 1 when it says not ok, 2 when it cannot connect (EACCES),
// 3 otherwise. The reply's error comes back through a pipe into *error.
int asNobody(const std::string& sock, const std::vector<gid_t>& groups, const std::string& req,
             std::string* error) {
  int fds[2];
  if (::pipe(fds) != 0) return 6;
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(fds[0]);
    if (::setgroups(groups.size(), groups.data()) != 0 || ::setgid(kNobody) != 0 || ::setuid(kNobody) != 0) ::_exit(4);
    try {
      Raw c(sock);
      if (!c.connected()) ::_exit(c.connectErrno() == EACCES ? 2 : 3);
      if (!c.send(req)) ::_exit(3);
      const std::string l = c.line();
      if (l.empty()) ::_exit(3);
      const json j = json::parse(l);
      const std::string e = j.value("error", std::string());
      (void)!::write(fds[1], e.data(), e.size());
      ::_exit(j.value("ok", false) ? 0 : 1);
    } catch (...) {
      ::_exit(5);
    }
  }
  ::close(fds[1]);
  error->clear();
  char buf[4096];
  pollfd p{fds[0], POLLIN, 0};
  for (ssize_t n; ::poll(&p, 1, 20000) > 0 && (n = ::read(fds[0], buf, sizeof buf)) > 0;)
    error->append(buf, static_cast<size_t>(n));
  ::close(fds[0]);
  ::kill(pid, SIGKILL);  // gone by now, unless it hung
  int st = 0;
  ::waitpid(pid, &st, 0);
  return WIFEXITED(st) ? WEXITSTATUS(st) : 7;
}

bool stillRecording(const std::string& sock) {
  const json st = capture::daemon::request(sock, {{"cmd", "status"}}, 20);
  return st.value("ok", false) && st["status"].value("recording", false);
}

}  // namespace

TEST(CaptureDaemon, HostileClientsNeitherCrashItNorStopTheTake) {
  if (::geteuid() != 0) GTEST_SKIP() << "needs root to connect as another user";
  if (!test::enterPrivateNetns()) return;
  const group* users = ::getgrnam("users");
  ASSERT_NE(users, nullptr) << "the test gives the socket the group \"users\"";
  const gid_t users_gid = users->gr_gid;
  test::TempDir tmp;
  ::chmod(tmp.str().c_str(), 0711);  // others may pass through to the socket; its mode decides
  const std::string studio = writeStudio(tmp, "users");
  const std::string sock = tmp.str("capture.sock");
  const std::string log = tmp.str("daemon.log");
  const pid_t pid = spawnDaemon(studio, log);
  for (int i = 0; i < 200 && !fs::exists(sock); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  ASSERT_TRUE(fs::exists(sock)) << readFileText(log);
  struct stat st {};
  ASSERT_EQ(::stat(sock.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0660u);
  EXPECT_EQ(st.st_gid, users_gid);
  ASSERT_TRUE(capture::daemon::request(sock, {{"cmd", "start"}, {"take", "hostile"}}).value("ok", false));

  // Invalid UTF-8: the request that once killed the daemon, then more of the kind.
  {
    Raw c(sock);
    ASSERT_TRUE(c.send("{\"cmd\": \"\xA1\"}\n"));
    const json r = c.reply();
    EXPECT_FALSE(r["ok"].get<bool>());
    EXPECT_NE(r["error"].get<std::string>().find("UTF-8"), std::string::npos) << r.dump();
    ASSERT_TRUE(c.send("{\"cmd\": \"start\", \"take\": \"\xFF\"}\n\xC0\xAF\n" + kStatus));
    EXPECT_FALSE(c.reply()["ok"].get<bool>());
    EXPECT_FALSE(c.reply()["ok"].get<bool>());
    EXPECT_TRUE(c.reply()["ok"].get<bool>());  // the same connection still serves
  }
  // Garbage: 64 kB of random bytes in 512 lines, each answered with a valid error.
  {
    std::mt19937 rng(5);
    std::string g;
    for (int l = 0; l < 512; ++l) {
      for (int k = 0; k < 127; ++k) {
        char ch = static_cast<char>(rng());
        g += ch == '\n' ? ' ' : ch;
      }
      g += '\n';
    }
    Raw c(sock);
    ASSERT_TRUE(c.send(g));
    int errors = 0;
    for (int l = 0; l < 512; ++l) errors += c.reply()["ok"].get<bool>() ? 0 : 1;
    EXPECT_EQ(errors, 512);
  }
  // Wrong fields and deep nesting.
  {
    Raw c(sock);
    ASSERT_TRUE(c.send("{\"cmd\": \"background\", \"frames\": \"x\"}\n{\"cmd\": \"start\", \"take\": 5}\n" +
                       std::string(100000, '[') + std::string(100000, ']') + "\n"));
    EXPECT_NE(c.reply()["error"].get<std::string>().find("frames"), std::string::npos);
    EXPECT_NE(c.reply()["error"].get<std::string>().find("take"), std::string::npos);
    EXPECT_FALSE(c.reply()["ok"].get<bool>());
  }
  // A huge line without a newline: refused and cut off.
  {
    Raw c(sock);
    c.send(std::string(300000, 'x'));
    const json r = c.reply();
    EXPECT_NE(r["error"].get<std::string>().find("longer than"), std::string::npos) << r.dump();
    EXPECT_TRUE(c.closedByDaemon());
  }
  // Half-sent: the client ends its side mid-request.
  {
    Raw c(sock);
    ASSERT_TRUE(c.send("{\"cmd\": \"sto"));
    c.shutWrite();
    const json r = c.reply();
    EXPECT_NE(r["error"].get<std::string>().find("incomplete"), std::string::npos) << r.dump();
  }
  // Half-sent and then silent, a client that floods and never reads, and 100 clients at once:
  // each of the 100 is answered while the other two hang on.
  Raw silent(sock);
  ASSERT_TRUE(silent.send("{\"cmd\": \"sta"));
  Raw flood(sock);
  std::string many;
  for (int i = 0; i < 20000; ++i) many += kStatus;
  std::thread flooder([&] { flood.send(many); });  // blocks once the daemon stops reading it
  {
    std::vector<std::unique_ptr<Raw>> crowd;
    for (int i = 0; i < 100; ++i) crowd.push_back(std::make_unique<Raw>(sock));
    for (auto& c : crowd) ASSERT_TRUE(c->connected() && c->send(kStatus));
    int answered = 0;
    for (auto& c : crowd) answered += c->reply()["ok"].get<bool>() ? 1 : 0;
    EXPECT_EQ(answered, 100);
  }
  flooder.join();
  EXPECT_TRUE(flood.closedByDaemon(30)) << "a client that never reads is cut off";

  // Users outside the socket's group: the socket's mode keeps them out ...
  std::string err;
  EXPECT_EQ(asNobody(sock, {}, "{\"cmd\": \"stop\"}\n", &err), 2);
  // ... a member may talk (status) ...
  EXPECT_EQ(asNobody(sock, {users_gid}, kStatus, &err), 0);
  // ... and where the socket's mode was widened by hand, an outsider may read but not control.
  ASSERT_EQ(::chmod(sock.c_str(), 0666), 0);
  EXPECT_EQ(asNobody(sock, {}, kStatus, &err), 0);
  EXPECT_EQ(asNobody(sock, {}, "{\"cmd\": \"stop\"}\n", &err), 1);
  EXPECT_NE(err.find("permission denied: uid 65534"), std::string::npos) << err;
  EXPECT_EQ(asNobody(sock, {}, "{\"cmd\": \"background\"}\n", &err), 1);
  // A stop naming another take stops nothing.
  EXPECT_FALSE(capture::daemon::request(sock, {{"cmd", "stop"}, {"take", "other"}}).value("ok", true));

  EXPECT_TRUE(stillRecording(sock)) << readFileText(log);
  // Three seconds of take at least, through all of the above.
  for (int i = 0; i < 200; ++i) {
    const json st = capture::daemon::request(sock, {{"cmd", "status"}}, 20);
    if (st["status"].value("sets_written", uint64_t{0}) >= 90) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  const json stopped = capture::daemon::request(sock, {{"cmd", "stop"}, {"take", "hostile"}});
  ASSERT_TRUE(stopped.value("ok", false)) << stopped.dump();
  EXPECT_EQ(stopped["take"]["status"], "complete");
  EXPECT_EQ(stopped["take"]["dropped_sets"], 0) << stopped.dump();
  ::kill(pid, SIGTERM);
  int wst = 0;
  ::waitpid(pid, &wst, 0);
  EXPECT_TRUE(WIFEXITED(wst) && WEXITSTATUS(wst) == 0) << readFileText(log);
  TakeReader r(tmp.str("takes/hostile"));
  EXPECT_EQ(r.info().status, "complete");
  EXPECT_EQ(r.info().dropped_sets, 0u);
  test::expectStampedTakeIntact(r, 90, readFileText(log));
  std::cout << "hostile clients: take of " << r.frameCount() << " sets, " << r.info().dropped_sets << " dropped\n";
}
