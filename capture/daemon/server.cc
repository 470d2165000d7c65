#include "capture/daemon/server.h"

#include <poll.h>
#include <signal.h>
#include <spdlog/spdlog.h>
#include <sys/signalfd.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

#include "capture/daemon/protocol.h"
#include "capture/recorder/recorder.h"
#include "core/error.h"
#include "core/fileio.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace mugen::capture::daemon {

namespace {

bool validTakeName(const std::string& n) {
  if (n.empty() || n.size() > 200 || n == "." || n == "..") return false;
  for (char c : n)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.')) return false;
  return true;
}

json takeSummary(const TakeInfo& t, const std::string& dir) {
  json cams = json::array();
  for (const auto& c : t.cameras)
    cams.push_back({{"name", c.name}, {"frames", c.frames_recorded}, {"dropped", c.dropped}, {"incomplete", c.incomplete}});
  return {{"dir", dir},
          {"status", t.status},
          {"error", t.error},
          {"frame_count", t.frame_count},
          {"dropped_sets", t.dropped_sets},
          {"incomplete_sets", t.incomplete_sets.size()},
          {"cameras", cams}};
}

class Server {
 public:
  Server(const StudioConfig& cfg, Recorder& rec) : cfg_(cfg), rec_(rec) {}

  json handle(const std::string& line) {
    json req;
    try {
      req = json::parse(line);
    } catch (const json::exception& e) {
      return {{"ok", false}, {"error", std::string("request is not JSON: ") + e.what()}};
    }
    if (!req.is_object() || !req.contains("cmd") || !req["cmd"].is_string())
      return {{"ok", false}, {"error", "request needs a string field \"cmd\""}};
    const std::string cmd = req["cmd"];
    try {
      if (cmd == "cameras") return {{"ok", true}, {"cameras", rec_.cameras()}};
      if (cmd == "status") return {{"ok", true}, {"status", rec_.status()}};
      if (cmd == "start") {
        const std::string name = req.value("take", "");
        MUGEN_CHECK(validTakeName(name), "start: take",
                    "\"" << name << "\" is not a valid take name (letters, digits, _ - .)");
        const std::string dir = (fs::path(cfg_.takes_dir) / name).string();
        std::error_code ec;
        fs::create_directories(cfg_.takes_dir, ec);
        rec_.startTake(dir, 0);
        current_ = dir;
        return {{"ok", true}, {"take", dir}};
      }
      if (cmd == "stop") {
        MUGEN_CHECK(rec_.recording() || !current_.empty(), "stop", "no take is being recorded");
        auto info = rec_.stopTake();
        json out = {{"ok", true}};
        if (info) out["take"] = takeSummary(*info, current_);
        current_.clear();
        return out;
      }
      if (cmd == "background") {
        MUGEN_CHECK(!rec_.recording(), "background", "cannot capture plates during a take");
        const int n = req.value("frames", 30);
        const auto plates = rec_.captureBackground(n, n / cfg_.fps * 4 + 10);
        json cams = json::array();
        for (size_t i = 0; i < plates.size(); ++i) {
          // Plates go into every take that starts afterwards (background/<cam>.png).
          const bool stored = plates[i].has_value();
          cams.push_back({{"name", cfg_.cameras[i].name}, {"stored", stored}});
        }
        return {{"ok", true}, {"frames", n}, {"cameras", cams}};
      }
      return {{"ok", false}, {"error", "unknown command \"" + cmd + "\" (cameras, status, background, start, stop)"}};
    } catch (const Error& e) {
      return {{"ok", false}, {"error", e.what()}};
    }
  }

 private:
  const StudioConfig& cfg_;
  Recorder& rec_;
  std::string current_;
};

int listenOn(const std::string& path) {
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  MUGEN_CHECK(fd >= 0, path, "cannot create a socket: " << std::strerror(errno));
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  MUGEN_CHECK(path.size() < sizeof(addr.sun_path), path, "socket path is too long");
  std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
  std::error_code ec;
  fs::create_directories(fs::path(path).parent_path(), ec);
  if (fs::exists(path)) {
    // A socket left by a daemon that died: remove it unless someone still answers there.
    const int probe = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    const bool alive = ::connect(probe, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0;
    ::close(probe);
    if (alive) {
      ::close(fd);
      throw Error(path, "another daemon is already listening here");
    }
    ::unlink(path.c_str());
  }
  // Bind with a restrictive umask so the socket is never reachable with wider permissions.
  const mode_t old = ::umask(0117);
  const int b = ::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr);
  const int bind_errno = errno;
  ::umask(old);
  if (b != 0) {
    ::close(fd);
    throw Error(path, std::string("cannot bind: ") + std::strerror(bind_errno));
  }
  ::chmod(path.c_str(), 0660);
  MUGEN_CHECK(::listen(fd, 8) == 0, path, "cannot listen: " << std::strerror(errno));
  return fd;
}

}  // namespace

int serve(const StudioConfig& config, const std::string& socket_path) {
  ::signal(SIGPIPE, SIG_IGN);
  ::signal(SIGXFSZ, SIG_IGN);  // a file-size limit must fail a write, not kill the daemon
  sigset_t sigs;
  sigemptyset(&sigs);
  sigaddset(&sigs, SIGTERM);
  sigaddset(&sigs, SIGINT);
  // Blocked before any thread starts, so only the signalfd below sees them.
  pthread_sigmask(SIG_BLOCK, &sigs, nullptr);
  const int sfd = ::signalfd(-1, &sigs, SFD_CLOEXEC);
  MUGEN_CHECK(sfd >= 0, "serve", "signalfd: " << std::strerror(errno));

  Rig rig;
  if (!config.rig.empty()) rig = Rig::load(config.rig);
  Recorder rec(config, rig);
  rec.start(/*require_all=*/false);
  const int lfd = listenOn(socket_path);
  spdlog::info("mugen-capture: serving {} cameras on {}", config.cameras.size(), socket_path);
  Server server(config, rec);
  bool stop = false;
  while (!stop) {
    pollfd p[2] = {{lfd, POLLIN, 0}, {sfd, POLLIN, 0}};
    if (::poll(p, 2, 1000) < 0) {
      if (errno == EINTR) continue;
      break;
    }
    if (p[1].revents & POLLIN) {
      signalfd_siginfo si{};
      (void)!::read(sfd, &si, sizeof si);
      spdlog::info("mugen-capture: signal {}: finishing", si.ssi_signo);
      stop = true;
      break;
    }
    if (!(p[0].revents & POLLIN)) continue;
    const int cfd = ::accept4(lfd, nullptr, nullptr, SOCK_CLOEXEC);
    if (cfd < 0) continue;
    std::string buf;
    char chunk[4096];
    for (;;) {
      pollfd cp{cfd, POLLIN, 0};
      if (::poll(&cp, 1, 30000) <= 0) break;
      const ssize_t n = ::recv(cfd, chunk, sizeof chunk, 0);
      if (n <= 0) break;
      buf.append(chunk, static_cast<size_t>(n));
      size_t nl;
      bool bad = false;
      while ((nl = buf.find('\n')) != std::string::npos) {
        const std::string line = buf.substr(0, nl);
        buf.erase(0, nl + 1);
        const std::string out = server.handle(line).dump() + "\n";
        if (::send(cfd, out.data(), out.size(), MSG_NOSIGNAL) < 0) bad = true;
      }
      if (bad) break;
      if (buf.size() > kMaxLineBytes) {
        const std::string out = json{{"ok", false}, {"error", "request line too long"}}.dump() + "\n";
        ::send(cfd, out.data(), out.size(), MSG_NOSIGNAL);
        break;
      }
    }
    ::close(cfd);
  }
  ::close(lfd);
  ::unlink(socket_path.c_str());
  rec.shutdown();
  ::close(sfd);
  return 0;
}

}  // namespace mugen::capture::daemon
