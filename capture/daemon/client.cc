#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "capture/camera/camera.h"
#include "capture/daemon/protocol.h"
#include "core/error.h"
#include "core/utf8.h"

namespace mugen::capture::daemon {

nlohmann::json request(const std::string& path, const nlohmann::json& req, double timeout_s) {
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  MUGEN_CHECK(fd >= 0, path, "cannot create a socket: " << std::strerror(errno));
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  MUGEN_CHECK(path.size() < sizeof(addr.sun_path), path, "socket path is too long");
  std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0)
    throw Error(path, std::string("cannot reach the daemon (is `mugen-capture serve` running?): ") +
                          std::strerror(errno));
  const std::string line = dumpJson(req) + "\n";
  size_t off = 0;
  while (off < line.size()) {
    const ssize_t w = ::send(fd, line.data() + off, line.size() - off, MSG_NOSIGNAL);
    MUGEN_CHECK(w > 0, path, "send failed: " << std::strerror(errno));
    off += static_cast<size_t>(w);
  }
  std::string resp;
  const double deadline = steadySeconds() + timeout_s;
  char buf[4096];
  while (resp.find('\n') == std::string::npos) {
    const double left = deadline - steadySeconds();
    MUGEN_CHECK(left > 0, path, "no answer from the daemon within " << timeout_s << " s");
    pollfd p{fd, POLLIN, 0};
    const int r = ::poll(&p, 1, static_cast<int>(left * 1000) + 1);
    if (r == 0) continue;
    MUGEN_CHECK(r > 0, path, "poll failed: " << std::strerror(errno));
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    MUGEN_CHECK(n > 0, path, "the daemon closed the connection without answering");
    resp.append(buf, static_cast<size_t>(n));
    MUGEN_CHECK(resp.size() <= kMaxLineBytes * 16, path, "answer is too long");
  }
  resp.resize(resp.find('\n'));
  try {
    return nlohmann::json::parse(resp);
  } catch (const nlohmann::json::exception& e) {
    throw Error(path, std::string("the daemon's answer is not JSON: ") + e.what());
  }
}

}  // namespace mugen::capture::daemon
