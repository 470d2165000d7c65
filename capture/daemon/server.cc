#include "capture/daemon/server.h"

#include <fcntl.h>
#include <grp.h>
#include <poll.h>
#include <signal.h>
#include <spdlog/spdlog.h>
#include <sys/signalfd.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <list>

#include "capture/camera/camera.h"
#include "capture/daemon/protocol.h"
#include "capture/daemon/server_limits.h"
#include "capture/recorder/recorder.h"
#include "core/error.h"
#include "core/fileio.h"
#include "core/utf8.h"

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

// Who is at the other end of a connection (SO_PEERCRED, SO_PEERGROUPS) and whether they may
// change state: root, the daemon's own user, or a member of the socket's group.
struct Peer {
  uid_t uid = static_cast<uid_t>(-1);
  gid_t gid = static_cast<gid_t>(-1);
  pid_t pid = 0;
  bool may_control = false;
};

Peer peerOf(int fd, gid_t socket_gid) {
  Peer p;
  ucred cred{};
  socklen_t len = sizeof cred;
  if (::getsockopt(fd, SOL_SOCKET, SO_PEERCRED, &cred, &len) != 0) return p;  // unknown: read only
  p.uid = cred.uid;
  p.gid = cred.gid;
  p.pid = cred.pid;
  bool member = cred.gid == socket_gid;
  if (!member) {
    std::vector<gid_t> groups(64);
    socklen_t glen = static_cast<socklen_t>(groups.size() * sizeof(gid_t));
    int r = ::getsockopt(fd, SOL_SOCKET, SO_PEERGROUPS, groups.data(), &glen);
    if (r != 0 && errno == ERANGE) {  // glen now says how much room the list needs
      groups.resize(glen / sizeof(gid_t));
      r = ::getsockopt(fd, SOL_SOCKET, SO_PEERGROUPS, groups.data(), &glen);
    }
    if (r == 0) {
      groups.resize(glen / sizeof(gid_t));
      member = std::find(groups.begin(), groups.end(), socket_gid) != groups.end();
    }
  }
  p.may_control = cred.uid == 0 || cred.uid == ::geteuid() || member;
  return p;
}

class Server {
 public:
  Server(const StudioConfig& cfg, Recorder& rec, std::string feed) : cfg_(cfg), rec_(rec), feed_(std::move(feed)) {}

  // Never throws: every failure, whatever the line holds, is an error reply.
  std::string handle(const std::string& line, const Peer& peer) {
    try {
      const Request req = parseRequest(line);
      if (changesState(req.cmd) && !peer.may_control) {
        spdlog::warn("mugen-capture: refused \"{}\" from uid {} (pid {}): not in the socket's group", req.cmd,
                     peer.uid, peer.pid);
        throw Error(req.cmd, "permission denied: uid " + std::to_string(peer.uid) +
                                 " is not in the control socket's group");
      }
      return replyLine(run(req));
    } catch (const Error& e) {
      return errorLine(e.what());
    } catch (const std::exception& e) {
      spdlog::error("mugen-capture: request failed: {}", printableUtf8(e.what()));
      return errorLine(std::string("internal error: ") + e.what());
    }
  }

 private:
  json run(const Request& req) {
    if (req.cmd == "cameras") return {{"ok", true}, {"cameras", rec_.cameras()}};
    if (req.cmd == "status") return {{"ok", true}, {"status", rec_.status()}};
    if (req.cmd == "monitor")
      return {{"ok", true}, {"feed", feed_}, {"rig", cfg_.rig}, {"fps", cfg_.fps}, {"cameras", rec_.cameras()}};
    if (req.cmd == "start") {
      MUGEN_CHECK(validTakeName(req.take), "start: take",
                  "\"" << req.take.substr(0, 200) << "\" is not a valid take name (letters, digits, _ - .)");
      const std::string dir = (fs::path(cfg_.takes_dir) / req.take).string();
      std::error_code ec;
      fs::create_directories(cfg_.takes_dir, ec);
      rec_.startTake(dir, 0);
      current_ = dir;
      current_name_ = req.take;
      return {{"ok", true}, {"take", dir}};
    }
    if (req.cmd == "stop") {
      MUGEN_CHECK(rec_.recording() || !current_.empty(), "stop", "no take is being recorded");
      // A stop that names a take stops only that one: a client that lost track cannot end another.
      MUGEN_CHECK(req.take.empty() || req.take == current_name_, "stop",
                  "the take being recorded is \"" << current_name_ << "\", not \"" << req.take.substr(0, 200) << "\"");
      auto info = rec_.stopTake();
      json out = {{"ok", true}};
      if (info) out["take"] = takeSummary(*info, current_);
      current_.clear();
      current_name_.clear();
      return out;
    }
    // background
    MUGEN_CHECK(!rec_.recording(), "background", "cannot capture plates during a take");
    const int n = req.frames;
    const auto plates = rec_.captureBackground(n, n / cfg_.fps * 4 + 10);
    json cams = json::array();
    for (size_t i = 0; i < plates.size(); ++i) {
      // Plates go into every take that starts afterwards (background/<cam>.png).
      cams.push_back({{"name", cfg_.cameras[i].name}, {"stored", plates[i].has_value()}});
    }
    return {{"ok", true}, {"frames", n}, {"cameras", cams}};
  }

  const StudioConfig& cfg_;
  Recorder& rec_;
  std::string feed_;  // the monitor feed's shared-memory name
  std::string current_, current_name_;
};

gid_t groupNamed(const std::string& name) {
  if (name.empty()) return ::getegid();
  const group* g = ::getgrnam(name.c_str());
  MUGEN_CHECK(g, "socket_group", "no group \"" << name << "\" on this machine");
  return g->gr_gid;
}

int listenOn(const std::string& path, gid_t gid) {
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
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
  const mode_t old = ::umask(0177);
  const int b = ::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr);
  const int bind_errno = errno;
  ::umask(old);
  if (b != 0) {
    ::close(fd);
    throw Error(path, std::string("cannot bind: ") + std::strerror(bind_errno));
  }
  if (gid != ::getegid() && ::chown(path.c_str(), static_cast<uid_t>(-1), gid) != 0) {
    const int e = errno;
    ::close(fd);
    ::unlink(path.c_str());
    throw Error(path, std::string("cannot give the socket group ") + std::to_string(gid) + ": " + std::strerror(e));
  }
  ::chmod(path.c_str(), 0660);
  MUGEN_CHECK(::listen(fd, kListenBacklog) == 0, path, "cannot listen: " << std::strerror(errno));
  return fd;
}

// One connection: bytes read but not yet a whole line, replies not yet sent.
struct Client {
  int fd = -1;
  Peer peer;
  std::string in, out;
  double last_active = 0;
  bool closing = false;  // close once `out` is sent
};

// The control connections, served from one thread without ever blocking on one client: a client
// that sends half a line, never reads, or floods is cut off alone, and the cameras keep recording.
class Connections {
 public:
  Connections(Server& server, gid_t socket_gid) : server_(server), gid_(socket_gid) {}
  ~Connections() {
    for (auto& c : clients_) ::close(c.fd);
  }

  void acceptAll(int lfd) {
    for (;;) {
      const int fd = ::accept4(lfd, nullptr, nullptr, SOCK_CLOEXEC | SOCK_NONBLOCK);
      if (fd < 0) return;
      if (clients_.size() >= kMaxClients) {
        const std::string out = errorLine("too many clients (" + std::to_string(kMaxClients) + ")");
        (void)!::send(fd, out.data(), out.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
        ::close(fd);
        continue;
      }
      clients_.push_back({fd, peerOf(fd, gid_), {}, {}, steadySeconds(), false});
    }
  }

  // The poll entries for the clients, in list order, after `fixed` entries the caller owns.
  void pollEntries(std::vector<pollfd>& p) const {
    for (const auto& c : clients_) {
      short ev = 0;
      if (!c.closing) ev |= POLLIN;
      if (!c.out.empty()) ev |= POLLOUT;
      p.push_back({c.fd, ev, 0});
    }
  }

  void serve(const pollfd* p) {
    const double now = steadySeconds();
    size_t i = 0;
    for (auto it = clients_.begin(); it != clients_.end(); ++i) {
      Client& c = *it;
      bool drop = false;
      if (p[i].revents & POLLIN) drop = !readFrom(c, now);
      if (!drop && !c.out.empty() && (p[i].revents & (POLLOUT | POLLIN))) drop = !writeTo(c, now);
      if (!drop && (p[i].revents & (POLLERR | POLLNVAL))) drop = true;
      if (!drop && (p[i].revents & POLLHUP) && !(p[i].revents & POLLIN)) drop = true;
      if (!drop && c.closing && c.out.empty()) drop = true;
      if (!drop && now - c.last_active > kClientIdleTimeoutS) drop = true;
      if (drop) {
        ::close(c.fd);
        it = clients_.erase(it);
      } else {
        ++it;
      }
    }
  }

  size_t size() const { return clients_.size(); }

 private:
  // False when the client is to be dropped now.
  bool readFrom(Client& c, double now) {
    char chunk[4096];
    for (int reads = 0; reads < 16; ++reads) {
      const ssize_t n = ::recv(c.fd, chunk, sizeof chunk, 0);
      if (n < 0) return errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR;
      if (n == 0) {
        // The client shut its side: a request without its newline is answered, then the end.
        if (!c.in.empty()) c.out += errorLine("request: incomplete (" + std::to_string(c.in.size()) +
                                              " bytes without a newline before the end)");
        c.in.clear();
        c.closing = true;
        return true;
      }
      c.last_active = now;
      c.in.append(chunk, static_cast<size_t>(n));
      size_t start = 0, nl;
      while (!c.closing && (nl = c.in.find('\n', start)) != std::string::npos) {
        c.out += server_.handle(c.in.substr(start, nl - start), c.peer);
        start = nl + 1;
        // A client that sends and never reads: its replies pile up, and it is cut off.
        if (c.out.size() > kMaxPendingReplyBytes) return false;
      }
      c.in.erase(0, start);
      if (c.in.size() > kMaxLineBytes) {
        c.out += errorLine("request: line longer than " + std::to_string(kMaxLineBytes) + " bytes");
        c.in.clear();
        c.closing = true;
      }
      if (c.closing) return true;
    }
    return true;
  }

  bool writeTo(Client& c, double now) {
    const ssize_t w = ::send(c.fd, c.out.data(), c.out.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
    if (w < 0) return errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR;
    c.out.erase(0, static_cast<size_t>(w));
    c.last_active = now;
    return true;
  }

  Server& server_;
  gid_t gid_;
  std::list<Client> clients_;
};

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

  const gid_t gid = groupNamed(config.socket_group);
  Rig rig;
  if (!config.rig.empty()) rig = Rig::load(config.rig);
  Recorder rec(config, rig);
  rec.start(/*require_all=*/false);
  const std::string feed = "/mugen-monitor-" + std::to_string(::getpid());
  rec.startMonitorFeed(feed, gid);
  const int lfd = listenOn(socket_path, gid);
  spdlog::info("mugen-capture: serving {} cameras on {} (group {})", config.cameras.size(), socket_path, gid);
  Server server(config, rec, feed);
  {
    Connections conns(server, gid);
    std::vector<pollfd> p;
    for (;;) {
      p.assign({{lfd, POLLIN, 0}, {sfd, POLLIN, 0}});
      conns.pollEntries(p);
      if (::poll(p.data(), p.size(), 1000) < 0) {
        if (errno == EINTR) continue;
        spdlog::error("mugen-capture: poll: {}", std::strerror(errno));
        break;
      }
      if (p[1].revents & POLLIN) {
        signalfd_siginfo si{};
        (void)!::read(sfd, &si, sizeof si);
        spdlog::info("mugen-capture: signal {}: finishing", si.ssi_signo);
        break;
      }
      conns.serve(p.data() + 2);
      if (p[0].revents & POLLIN) conns.acceptAll(lfd);
    }
  }
  ::close(lfd);
  ::unlink(socket_path.c_str());
  rec.shutdown();
  ::close(sfd);
  return 0;
}

}  // namespace mugen::capture::daemon
