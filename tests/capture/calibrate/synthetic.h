// Synthetic calibration data for the calibration tests: a studio ring rig, board poses the
// virtual studio would use, and the corners every camera would detect (projected exactly, plus
// Gaussian noise).
#pragma once

#include <random>
#include <vector>

#include "capture/calibrate/bundle.h"
#include "capture/calibrate/extrinsics.h"
#include "capture/studio/calib_record.h"
#include "capture/studio/rig_builder.h"

namespace mugen::calib::synth {

// The solver tests' ring: one tier at 3 m aimed at 1 m, a 60 degree lens (the studio's first
// rig; the tests' numbers were set on it, and the solver does not care which ring).
inline studio::RingRigSpec ringSpec() {
  studio::RingRigSpec spec;
  spec.camera_heights_m = {3.0};
  spec.aim_heights_m = {1.0};
  spec.hfov_deg = 60;
  spec.volume_half_m = 0.55;
  spec.volume_top_m = 1.9;
  return spec;
}

inline Rig ringRig(int cameras = 8, int width = 1024, int height = 768) {
  studio::RingRigSpec spec = ringSpec();
  spec.cameras = cameras;
  spec.width = width;
  spec.height = height;
  return studio::makeRingRig(spec);
}

// Corners of every fully visible board, with noise of `sigma` px.
inline std::vector<RigObservation> observe(const Rig& rig, const BoardSpec& board,
                                           const std::vector<Eigen::Isometry3d>& world_from_board,
                                           double sigma, uint32_t seed = 7) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0, sigma);
  std::vector<RigObservation> out;
  for (uint32_t f = 0; f < world_from_board.size(); ++f)
    for (int c = 0; c < static_cast<int>(rig.cameras.size()); ++c) {
      const Camera& cam = rig.cameras[c];
      if (!studio::boardFullyVisible(cam, board, world_from_board[f])) continue;
      RigObservation o{c, f, {}};
      for (const auto& p : board.objectPoints())
        o.corners.push_back(cam.project(world_from_board[f] * p) +
                            Eigen::Vector2d(noise(rng), noise(rng)));
      out.push_back(std::move(o));
    }
  return out;
}

inline double rotationAngleDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a * b.transpose()).angle() * 180 / M_PI;
}

// A poor start for the bundle adjustment: every camera turned by about 0.6 degrees and moved
// about 2 cm, focal lengths off by 2 and 1.5 %, the principal point off by (4, -3) px, and every
// board after the first moved alike.
inline void perturb(BundleProblem* p, uint32_t seed = 5) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0, 1);
  const auto turn = [&] { return rotationExp(Eigen::Vector3d(n(rng), n(rng), n(rng)) * 0.01); };
  for (Camera& c : p->cameras) {
    c.cam_from_world.linear() = turn() * c.cam_from_world.linear();
    c.cam_from_world.translation() += Eigen::Vector3d(n(rng), n(rng), n(rng)) * 0.02;
    c.fx *= 1.02;
    c.fy *= 0.985;
    c.cx += 4;
    c.cy -= 3;
  }
  for (size_t b = 1; b < p->world_from_board.size(); ++b) {
    p->world_from_board[b].linear() = turn() * p->world_from_board[b].linear();
    p->world_from_board[b].translation() += Eigen::Vector3d(n(rng), n(rng), n(rng)) * 0.02;
  }
}

}  // namespace mugen::calib::synth
