// Scheduling for the threads that must not wait: the ones that take packets off the wire, fire
// triggers and hand frames to the sync. On a busy host a descheduled receive thread overflows
// its socket and loses whole frames; a late trigger thread makes frames miss their set.
#pragma once

#include <string>

namespace mugen::capture {

enum class ThreadPriority { kNormal, kRealtime };

// Raises the calling thread: SCHED_FIFO at `rt_priority` where permitted (root, CAP_SYS_NICE,
// or RLIMIT_RTPRIO as the systemd unit sets it), else nice -10 where permitted, else nothing.
// Returns what it got ("realtime", "nice -10", "normal"), which status reports.
std::string raiseThisThread(int rt_priority = 10);
// Back to SCHED_OTHER at nice 0 (a thread that was created by a raised one).
void lowerThisThread();
// Names the calling thread (15 characters at most), for top -H and /proc/PID/task/TID/comm.
void nameThisThread(const std::string& name);

}  // namespace mugen::capture
