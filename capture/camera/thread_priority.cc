#include "capture/camera/thread_priority.h"

#include <pthread.h>
#include <sched.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

namespace mugen::capture {

namespace {
pid_t tid() { return static_cast<pid_t>(::syscall(SYS_gettid)); }
}  // namespace

std::string raiseThisThread(int rt_priority) {
  sched_param p{};
  p.sched_priority = rt_priority;
  if (::pthread_setschedparam(::pthread_self(), SCHED_FIFO, &p) == 0) return "realtime";
  // nice is per thread on Linux: PRIO_PROCESS with a thread id changes only that thread.
  if (::setpriority(PRIO_PROCESS, static_cast<id_t>(tid()), -10) == 0) return "nice -10";
  return "normal";
}

void lowerThisThread() {
  sched_param p{};
  p.sched_priority = 0;
  ::pthread_setschedparam(::pthread_self(), SCHED_OTHER, &p);
  ::setpriority(PRIO_PROCESS, static_cast<id_t>(tid()), 0);
}

void nameThisThread(const std::string& name) {
  ::pthread_setname_np(::pthread_self(), name.substr(0, 15).c_str());
}

}  // namespace mugen::capture
