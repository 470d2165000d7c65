// `reconstruct --follow`: reconstructs a take while it is being recorded. The follower reads only
// what the recorder has committed (the index's whole entries, each written after its records),
// through a snapshot of that prefix that TakeReader opens as a finished take (frames/ and the
// plates linked, index.wal copied up to the committed entry, take.json saying so), reconstructs
// sets in a TBB pipeline as they are committed, and appends them to the clip in take order. When the
// take's take.json leaves "recording" it reconstructs what is left and finishes the clip. It only
// reads the take, at a lowered priority: a follower that cannot keep up falls behind (and says
// by how much), the recording does not slow down.
#pragma once

#include <atomic>
#include <nlohmann/json.hpp>

#include "preprocess/reconstruct/pipeline.h"

namespace mugen::reconstruct {

struct FollowOptions {
  double poll_s = 0.2;           // how often the take is looked at when nothing is new
  double start_timeout_s = 60;   // how long to wait for the take to appear
  int nice = 10;                 // the follower's niceness (0: leave it)
  // Set (from a signal handler) to stop early: the frames in flight finish, no clip is written,
  // and the report says how far the follower got.
  const std::atomic<bool>* stop = nullptr;
};

// The clip of the whole take, as reconstructTake would write it (frames, order, content); the
// report adds "follow": how far behind the recording it was and how long after the take's end
// the clip was complete. Needs a capture volume in the config or the rig (a derived one needs
// the whole take). opt.first_frame / end_frame are not supported here.
nlohmann::json followTake(const ReconstructOptions& opt, const ReconstructConfig& config,
                          const SkeletonHook& skeleton = nullptr, const FollowOptions& follow = {});

}  // namespace mugen::reconstruct
