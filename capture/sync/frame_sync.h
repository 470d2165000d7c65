// Assembles frame sets from per-camera frame streams.
//
// Hardware-trigger mode: every camera sees every trigger pulse, so a camera's n-th frame since
// the start (by its device frame counter, where a gap is a lost frame) belongs to set n.
// Software mode: each set has a nominal time (the moment its software trigger fired, or a
// regular grid for free-running cameras); a frame joins the set whose nominal time, plus the
// camera's learned transfer latency, it follows by at most the tolerance (frames are never
// early; a quarter period of early slack absorbs clock noise).
// In both modes a set that lacks a camera is emitted as incomplete; a frame is never moved to
// another set to fill a gap. Frames that fit nowhere (outside the tolerance, too late, twice
// for one set) are counted as dropped per camera.
#pragma once

#include <algorithm>
#include <cstdint>
#include <map>
#include <optional>
#include <vector>

#include "capture/camera/camera.h"
#include "capture/config/studio_config.h"

namespace mugen::capture {

struct FrameSet {
  uint32_t index = 0;
  double time_s = 0;  // nominal time on the steady clock
  std::vector<std::optional<CameraFrame>> frames;
  bool complete() const {
    for (const auto& f : frames)
      if (!f) return false;
    return true;
  }
};

class FrameSync {
 public:
  // `patience_s`: how long after its nominal time a set waits for missing cameras.
  FrameSync(size_t cameras, SyncMode mode, double fps, double tolerance_s, double patience_s);

  // Software mode: set `index` was triggered at `time_s` (steady clock). Without triggers
  // (free-running cameras) the grid starts at the first frame.
  void addTrigger(uint32_t index, double time_s);
  // Software triggers are fired per camera (a GigE trigger is a round trip to each camera), so
  // each camera's own firing time is its frames' reference when known.
  void addCameraTrigger(size_t camera, uint32_t index, double time_s);
  // The camera answers only this take's software triggers: a frame that comes before its first
  // trigger is registered answers an earlier one and is not the take's (never placed by grid).
  void expectCameraTriggers(size_t camera);
  // The camera's trigger for set `index` was never fired (its trigger thread was stalled past
  // that tick): the set lacks the camera, counted as dropped ("untriggered"). In hardware mode
  // the camera's device counter did not advance for it, so its later frames map past the set.
  void skipCameraTrigger(size_t camera, uint32_t index);
  // Set 0 moved to a later tick (the take begins at the first tick a trigger was fired for):
  // the tick schedule so far is forgotten and set 0's nominal time is `time_s`.
  void restartTriggers(double time_s);
  // Free-running cameras (no triggers): the take starts at `time_s`, the moment the frames
  // began to be pushed. Frames from before it are not the take's. Set 0 is the first moment a
  // camera delivers at least a quarter period later, and a frame that came from another camera
  // up to a quarter period before that still joins set 0. Without this, the take's first frame
  // opens set 0, and a camera whose frame of the same moment came just before the start begins
  // at set 1.
  void startAt(double time_s);
  void push(size_t camera, CameraFrame frame);
  // Sets that are final (complete, or past their patience) in index order.
  std::vector<FrameSet> poll(double now_s);
  // Ends the take at set `last`: later frames are not the take's (ignored, not counted).
  void setLast(uint32_t last) { last_ = last; }
  bool done() const { return last_ && next_emit_ > *last_; }
  // Everything still pending (at the end of a take), in index order. The take is over then:
  // frames pushed afterwards are not the take's (ignored, not counted).
  std::vector<FrameSet> flush();

  uint64_t dropped(size_t camera) const { return dropped_[camera]; }
  // Why frames were dropped, per camera: outside every set's window, after their set was
  // final, a second frame for one set, or never triggered (the trigger thread was stalled).
  struct DropReasons {
    uint64_t unplaced = 0, late = 0, duplicate = 0, untriggered = 0;
  };
  const DropReasons& dropReasons(size_t camera) const { return reasons_[camera]; }
  uint32_t nextIndex() const { return next_emit_; }

 private:
  std::optional<uint32_t> place(size_t camera, const CameraFrame& f);
  double nominal(uint32_t index) const;
  // How early a software-mode frame may come for its set (clock noise; frames are never early).
  double earlySlack() const { return std::min(0.25 * period_, period_ - tolerance_); }
  FrameSet emptySet(uint32_t index) const;

  size_t n_;
  SyncMode mode_;
  double period_, tolerance_, patience_;
  std::map<uint32_t, double> triggers_;
  std::vector<std::map<uint32_t, double>> cam_triggers_;
  std::vector<bool> expects_triggers_;
  std::vector<std::optional<uint32_t>> first_fired_;   // per camera, its first trigger of the take
  std::vector<std::vector<uint32_t>> skipped_;         // per camera, ascending: triggers not fired
  std::vector<uint64_t> skips_passed_;  // per camera, skipped triggers behind its placed frames
  std::optional<double> grid_origin_;
  double grid_correction_ = 0;  // how far the free-running grid has moved early since its start
  std::vector<std::optional<uint64_t>> first_id_;
  std::vector<std::optional<uint64_t>> last_raw_;
  std::vector<uint64_t> unwrapped_;
  std::vector<std::optional<double>> latency_;
  std::vector<uint64_t> dropped_;
  std::vector<DropReasons> reasons_;
  std::map<uint32_t, FrameSet> pending_;
  std::map<uint32_t, double> first_arrival_;  // hardware mode: when a set's first frame came
  uint32_t next_emit_ = 0;
  bool before_start_ = false;
  std::optional<double> not_before_;
  std::vector<std::optional<CameraFrame>> held_;  // per camera, frames from before the grid
  void pushPlaced(size_t camera, CameraFrame frame);
  std::optional<uint32_t> last_;
  bool closed_ = false;
  std::vector<int64_t> newest_;  // newest set index per camera
};

}  // namespace mugen::capture
