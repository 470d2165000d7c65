// The Slurm commands mugen uses, run from the PATH: sbatch --parsable, squeue with a
// delimiter-separated --format and no header, scancel. Nothing is read from Slurm's human tables.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace mugen::cluster {

struct ToolResult {
  int status = 0;  // exit status; 127 when the program could not be started
  std::string out, err;
};

// Runs argv[0] (looked up in the PATH) with the arguments; captures stdout and stderr.
ToolResult runTool(const std::vector<std::string>& argv);

// A shell-quoted command line, for printing what was (or would be) run.
std::string shellLine(const std::vector<std::string>& argv);
std::string shellQuote(const std::string& s);

// Runs `sbatch --parsable ARGS...`; returns the job id. Throws mugen::Error with sbatch's message.
std::string sbatch(const std::vector<std::string>& args);

// One array task's or job's state as squeue reports it ("PENDING", "RUNNING", "COMPLETED",
// "FAILED", "CANCELLED", "OUT_OF_MEMORY", "NODE_FAIL", "TIMEOUT", ...) and the reason.
struct QueueEntry {
  std::string state, reason;
};

// squeue --noheader --array --states=all --format "%i|%T|%r" for the given job ids: keys are
// "JOB" for plain jobs and "JOB_TASK" for array tasks (a pending array's unstarted tasks appear as
// "JOB_[a-b]" and are expanded). Jobs Slurm has forgotten (MinJobAge) are absent.
std::map<std::string, QueueEntry> squeue(const std::vector<std::string>& job_ids);

// scancel the ids; errors are reported, not thrown (a job may have ended meanwhile).
void scancel(const std::vector<std::string>& ids);

// True for states after which the job will not run again by itself.
bool finalState(const std::string& state);

}  // namespace mugen::cluster
