#include "preprocess/cluster/slurm.h"

#include <poll.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <sstream>

#include "core/error.h"

extern char** environ;

namespace mugen::cluster {
namespace {

std::string trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t\r\n"), b = s.find_last_not_of(" \t\r\n");
  return a == std::string::npos ? "" : s.substr(a, b - a + 1);
}

// "1_[2-4,7]" -> 1_2 1_3 1_4 1_7; anything else as it is.
std::vector<std::string> expandArrayId(const std::string& id) {
  const size_t us = id.find("_["), close = id.rfind(']');
  if (us == std::string::npos || close == std::string::npos || close < us) return {id};
  const std::string job = id.substr(0, us);
  std::vector<std::string> out;
  std::stringstream parts(id.substr(us + 2, close - us - 2));
  std::string part;
  while (std::getline(parts, part, ',')) {
    const size_t pct = part.find('%');  // "0-9%2": a throttle, not part of the range
    if (pct != std::string::npos) part.resize(pct);
    const size_t dash = part.find('-');
    try {
      const long a = std::stol(part.substr(0, dash));
      const long b = dash == std::string::npos ? a : std::stol(part.substr(dash + 1));
      for (long t = a; t <= b; ++t) out.push_back(job + "_" + std::to_string(t));
    } catch (const std::exception&) {
      out.push_back(job + "_" + part);
    }
  }
  return out;
}

}  // namespace

std::string shellQuote(const std::string& s) {
  if (!s.empty() && s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-+=/.,:%@") ==
                        std::string::npos)
    return s;
  std::string o = "'";
  for (char c : s) o += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return o + "'";
}

std::string shellLine(const std::vector<std::string>& argv) {
  std::string o;
  for (const auto& a : argv) {
    if (!o.empty()) o += ' ';
    o += shellQuote(a);
  }
  return o;
}

ToolResult runTool(const std::vector<std::string>& argv) {
  ToolResult r;
  int out_pipe[2], err_pipe[2];
  MUGEN_CHECK(::pipe(out_pipe) == 0 && ::pipe(err_pipe) == 0, argv[0], "cannot make a pipe: " << std::strerror(errno));
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, out_pipe[1], 1);
  posix_spawn_file_actions_adddup2(&fa, err_pipe[1], 2);
  posix_spawn_file_actions_addclose(&fa, out_pipe[0]);
  posix_spawn_file_actions_addclose(&fa, err_pipe[0]);
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = 0;
  const int rc = ::posix_spawnp(&pid, argv[0].c_str(), &fa, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  ::close(out_pipe[1]);
  ::close(err_pipe[1]);
  if (rc != 0) {
    ::close(out_pipe[0]);
    ::close(err_pipe[0]);
    r.status = 127;
    r.err = argv[0] + ": cannot run: " + std::strerror(rc) + " (is Slurm installed and on the PATH?)";
    return r;
  }
  pollfd fds[2] = {{out_pipe[0], POLLIN, 0}, {err_pipe[0], POLLIN, 0}};
  std::string* bufs[2] = {&r.out, &r.err};
  int open_fds = 2;
  while (open_fds > 0) {
    if (::poll(fds, 2, -1) < 0) {
      if (errno == EINTR) continue;
      break;
    }
    for (int i = 0; i < 2; ++i) {
      if (fds[i].fd < 0 || !(fds[i].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      char buf[4096];
      const ssize_t n = ::read(fds[i].fd, buf, sizeof buf);
      if (n > 0) {
        bufs[i]->append(buf, static_cast<size_t>(n));
      } else {
        ::close(fds[i].fd);
        fds[i].fd = -1;
        --open_fds;
      }
    }
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return r;
}

std::string sbatch(const std::vector<std::string>& args) {
  std::vector<std::string> argv = {"sbatch", "--parsable"};
  argv.insert(argv.end(), args.begin(), args.end());
  const ToolResult r = runTool(argv);
  MUGEN_CHECK(r.status == 0, "sbatch", "failed (exit " << r.status << "): " << trim(r.err + r.out));
  // --parsable: "jobid" or "jobid;cluster".
  const std::string line = trim(r.out.substr(0, r.out.find('\n')));
  const std::string id = line.substr(0, line.find(';'));
  MUGEN_CHECK(!id.empty() && id.find_first_not_of("0123456789") == std::string::npos, "sbatch",
              "unexpected --parsable output \"" << trim(r.out) << "\"");
  return id;
}

std::map<std::string, QueueEntry> squeue(const std::vector<std::string>& job_ids) {
  std::map<std::string, QueueEntry> out;
  if (job_ids.empty()) return out;
  std::string list;
  for (const auto& j : job_ids) list += (list.empty() ? "" : ",") + j;
  const ToolResult r =
      runTool({"squeue", "--noheader", "--array", "--states=all", "--format=%i|%T|%r", "--jobs=" + list});
  if (r.status != 0) return out;  // every id forgotten: "Invalid job id specified"
  std::stringstream lines(r.out);
  std::string line;
  while (std::getline(lines, line)) {
    const size_t a = line.find('|'), b = line.find('|', a == std::string::npos ? a : a + 1);
    if (a == std::string::npos || b == std::string::npos) continue;
    const QueueEntry e{trim(line.substr(a + 1, b - a - 1)), trim(line.substr(b + 1))};
    for (const auto& id : expandArrayId(trim(line.substr(0, a)))) out[id] = e;
  }
  return out;
}

void scancel(const std::vector<std::string>& ids) {
  if (ids.empty()) return;
  std::vector<std::string> argv = {"scancel"};
  argv.insert(argv.end(), ids.begin(), ids.end());
  const ToolResult r = runTool(argv);
  if (r.status != 0) std::fprintf(stderr, "scancel: %s\n", trim(r.err).c_str());
}

bool finalState(const std::string& s) {
  return s == "COMPLETED" || s == "FAILED" || s == "CANCELLED" || s == "OUT_OF_MEMORY" || s == "NODE_FAIL" ||
         s == "TIMEOUT" || s == "BOOT_FAIL" || s == "DEADLINE" || s == "PREEMPTED" || s == "REVOKED" ||
         s == "SPECIAL_EXIT";
}

}  // namespace mugen::cluster
