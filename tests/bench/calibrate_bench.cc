// The rig's bundle adjustment: time per bundleAdjust on the calibration tests' 8-camera ring
// (16 board poses and the floor pose, corners with 0.1 px of noise), started from poses and
// intrinsics perturbed as in BundleAdjust.RecoversRingRigFromPerturbedStart. Counters:
// iterations, the final RMS (px), and the worst camera's centre (mm), orientation (degrees) and
// focal length (%) error against the truth. Arguments: the RefineIntrinsics value (10 pinhole,
// 15 all).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <random>

#include "capture/calibrate/bundle.h"
#include "tests/capture/calibrate/synthetic.h"

namespace {

namespace calib = mugen::calib;

struct RingProblem {
  mugen::Rig truth;
  calib::BundleProblem start;
};

RingProblem ringProblem() {
  RingProblem r;
  r.truth = calib::synth::ringRig(8);
  const calib::BoardSpec board = calib::parseBoardSpec("checker:9x6:0.1");
  const auto poses = mugen::studio::calibrationPoses(r.truth, board, 16, 3, 2, "bench");
  const auto obs = calib::synth::observe(r.truth, board, poses, 0.1);
  calib::BundleProblem& p = r.start;
  p.cameras = r.truth.cameras;
  p.world_from_board = poses;
  p.board_fixed.assign(poses.size(), false);
  p.board_fixed[0] = true;
  p.board_points = board.objectPoints();
  for (const auto& o : obs) p.observations.push_back({o.camera, static_cast<int>(o.frame), o.corners});
  calib::synth::perturb(&p);
  return r;
}

void BM_BundleAdjustRing(benchmark::State& state) {
  const RingProblem r = ringProblem();
  calib::BundleOptions o;
  o.refine = static_cast<calib::RefineIntrinsics>(state.range(0));
  calib::BundleProblem p;
  calib::BundleResult res;
  for (auto _ : state) {
    state.PauseTiming();
    p = r.start;
    state.ResumeTiming();
    res = calib::bundleAdjust(p, o);
  }
  double centre = 0, rot = 0, focal = 0;
  for (size_t c = 0; c < r.truth.cameras.size(); ++c) {
    const mugen::Camera& t = r.truth.cameras[c];
    const mugen::Camera& e = p.cameras[c];
    centre = std::max(centre, 1000 * (t.center() - e.center()).norm());
    rot = std::max(rot, calib::synth::rotationAngleDeg(t.cam_from_world.linear(), e.cam_from_world.linear()));
    focal = std::max(focal, 100 * std::abs(e.fx / t.fx - 1));
  }
  state.counters["iterations"] = res.iterations;
  state.counters["final_rms_px"] = res.final_rms_px;
  state.counters["centre_mm"] = centre;
  state.counters["rotation_deg"] = rot;
  state.counters["focal_pct"] = focal;
}
BENCHMARK(BM_BundleAdjustRing)->Arg(10)->Arg(15)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
