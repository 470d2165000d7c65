// A real one-node Slurm cluster for tests: munged, slurmctld and slurmd (Debian's slurm-wlm and
// munge) started as root in the foreground from a config generated in a temporary folder (this
// host as the node, on loopback, free ports, state and spool in the folder, its own munge key),
// and stopped by the process ids started here. SLURM_CONF is set for this process, so the Slurm
// commands that mugen runs talk to this cluster.
#pragma once

#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "tests/support/test_support.h"

namespace mugen::test {

class SlurmCluster {
 public:
  SlurmCluster() = default;
  SlurmCluster(const SlurmCluster&) = delete;
  SlurmCluster& operator=(const SlurmCluster&) = delete;
  ~SlurmCluster() { stop(); }

  // Starts the cluster with `cpus` CPUs on the node; returns "" or why Slurm cannot start here.
  std::string start(int cpus = 2) {
    if (::geteuid() != 0) return "Slurm's daemons need root here, and this is not root";
    for (const char* p : {"/usr/sbin/munged", "/usr/sbin/mungekey", "/usr/sbin/slurmctld", "/usr/sbin/slurmd",
                          "/usr/bin/sbatch", "/usr/bin/squeue", "/usr/bin/scancel", "/usr/bin/sinfo"})
      if (!std::filesystem::exists(p)) return std::string(p) + " is not installed (tools/install-deps.sh)";
    const std::string d = dir_.str();
    ::chmod(d.c_str(), 0700);  // munged refuses keys and sockets in a folder others may write
    for (const char* sub : {"state", "spool"}) std::filesystem::create_directories(dir_.path() / sub);
    if (runCommand("/usr/sbin/mungekey --create --force --keyfile=" + d + "/munge.key") != 0)
      return "mungekey could not make a key";
    char host[256] = {};
    ::gethostname(host, sizeof host - 1);
    const int ctld_port = freePort(), slurmd_port = freePort();
    const long mem_mb = std::max(256L, ::sysconf(_SC_PHYS_PAGES) / 1024 * ::sysconf(_SC_PAGESIZE) / 1024 * 8 / 10);
    std::ofstream(d + "/slurm.conf")
        << "ClusterName=mugentest\nSlurmctldHost=" << host << "(127.0.0.1)\nSlurmUser=root\nSlurmdUser=root\n"
        << "AuthType=auth/munge\nCredType=cred/munge\nAuthInfo=socket=" << d << "/munge.sock\n"
        << "ProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\nJobAcctGatherType=jobacct_gather/none\n"
        << "AccountingStorageType=accounting_storage/none\nJobCompType=jobcomp/none\nMpiDefault=none\n"
        << "SchedulerType=sched/backfill\nSelectType=select/cons_tres\nSelectTypeParameters=CR_CPU\n"
        << "ReturnToService=2\nSlurmctldPort=" << ctld_port << "\nSlurmdPort=" << slurmd_port << "\n"
        << "StateSaveLocation=" << d << "/state\nSlurmdSpoolDir=" << d << "/spool\n"
        << "SlurmctldPidFile=" << d << "/slurmctld.pid\nSlurmdPidFile=" << d << "/slurmd.pid\n"
        << "SlurmctldLogFile=" << d << "/slurmctld.log\nSlurmdLogFile=" << d << "/slurmd.log\n"
        << "NodeName=" << host << " NodeAddr=127.0.0.1 CPUs=" << cpus << " RealMemory=" << mem_mb << " State=UNKNOWN\n"
        << "PartitionName=debug Nodes=" << host << " Default=YES MaxTime=INFINITE State=UP\n";
    ::setenv("SLURM_CONF", (d + "/slurm.conf").c_str(), 1);
    munged_ = spawn({"/usr/sbin/munged", "-F", "--force", "--socket=" + d + "/munge.sock", "--key-file=" + d + "/munge.key",
                     "--pid-file=" + d + "/munged.pid", "--log-file=" + d + "/munged.log", "--seed-file=" + d + "/munged.seed"},
                    d + "/munged.out");
    if (!waitFor([&] { return std::filesystem::exists(d + "/munge.sock"); }, 10)) return "munged did not start: " + tail("munged.log");
    slurmctld_ = spawn({"/usr/sbin/slurmctld", "-D", "-f", d + "/slurm.conf"}, d + "/slurmctld.out");
    slurmd_ = spawn({"/usr/sbin/slurmd", "-D", "-f", d + "/slurm.conf"}, d + "/slurmd.out");
    const bool idle = waitFor([] {
      std::string out;
      return runCommand("sinfo --noheader --format=%T", &out) == 0 && out.find("idle") != std::string::npos;
    }, 30);
    if (!idle) return "the node did not become idle: " + tail("slurmctld.log") + tail("slurmd.log");
    return "";
  }

  // Cancels every job, waits for the queue to empty, and ends the daemons started here.
  void stop() {
    if (slurmctld_ > 0) {
      runCommand("scancel --full --user=root");
      waitFor([] {
        std::string out;
        return runCommand("squeue --noheader --format=%i", &out) != 0 || out.empty();
      }, 20);
    }
    for (pid_t* p : {&slurmd_, &slurmctld_, &munged_}) {
      if (*p <= 0) continue;
      ::kill(*p, SIGTERM);
      int status = 0;
      bool gone = false;
      for (int i = 0; i < 100 && !gone; ++i) {
        gone = ::waitpid(*p, &status, WNOHANG) == *p;
        if (!gone) std::this_thread::sleep_for(std::chrono::milliseconds(50));
      }
      if (!gone) {
        ::kill(*p, SIGKILL);
        ::waitpid(*p, &status, 0);
      }
      *p = -1;
    }
  }

  std::string log(const std::string& name) const { return tail(name); }

 private:
  static int freePort() {
    const int s = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a);
    socklen_t n = sizeof a;
    ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &n);
    ::close(s);
    return ntohs(a.sin_port);
  }

  static pid_t spawn(const std::vector<std::string>& argv, const std::string& out) {
    const pid_t pid = ::fork();
    if (pid == 0) {
      ::setsid();
      std::FILE* f = std::fopen(out.c_str(), "w");
      if (f) {
        ::dup2(::fileno(f), 1);
        ::dup2(::fileno(f), 2);
      }
      std::vector<char*> args;
      for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      ::execv(args[0], args.data());
      ::_exit(127);
    }
    return pid;
  }

  template <class F>
  static bool waitFor(F f, double seconds) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < end) {
      if (f()) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return f();
  }

  std::string tail(const std::string& name) const {
    std::ifstream in(dir_.str(name));
    std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    return "\n[" + name + "] " + (all.size() > 2000 ? all.substr(all.size() - 2000) : all);
  }

  TempDir dir_;
  pid_t munged_ = -1, slurmctld_ = -1, slurmd_ = -1;
};

}  // namespace mugen::test
