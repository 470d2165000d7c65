// The linking bar on the virtual studio's built-in actor (idle, walk, wave, jump and crouch, 50
// frames each, default threshold): the graph is strongly connected and, averaged over the ordered
// pairs of different clips, at least 24 % of frames are transitionable.
//
// Two versions: the whole pipeline through the programs (studio record -> reconstruct -> link),
// which runs once those commands exist, and one that skips the cameras: the actor's own closed
// mesh is voxelised and thinned by the project's skeleton code, then linked.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>

#include "capture/studio/builtin_actor.h"
#include "core/clip.h"
#include "core/fileio.h"
#include "core/graph.h"
#include "preprocess/link/link_command.h"
#include "preprocess/skeleton/skeleton_from_volume.h"
#include "tests/support/test_support.h"

namespace mugen::link {
namespace {

constexpr int kFrames = 50;
constexpr double kFps = 30;
const char* const kMotions[] = {"idle", "walk", "wave", "jump", "crouch"};

// Inside voxels of a closed mesh: each column of voxel centres is crossed by the triangles above
// it; between alternate crossings is inside.
skeleton::VoxelVolume voxelise(const Mesh& mesh, double voxel) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
  for (const auto& p : mesh.positions) {
    lo = lo.cwiseMin(p.cast<double>());
    hi = hi.cwiseMax(p.cast<double>());
  }
  lo -= Eigen::Vector3d::Constant(3 * voxel);
  hi += Eigen::Vector3d::Constant(3 * voxel);
  const int nx = static_cast<int>(std::ceil((hi.x() - lo.x()) / voxel));
  const int ny = static_cast<int>(std::ceil((hi.y() - lo.y()) / voxel));
  const int nz = static_cast<int>(std::ceil((hi.z() - lo.z()) / voxel));
  skeleton::VoxelVolume v(nx, ny, nz, voxel, lo);
  std::vector<std::vector<double>> cross(static_cast<size_t>(nx) * ny);
  // Column centres nudged off the lattice so that no ray runs exactly through a mesh edge.
  const double eps = 1.234e-4;
  for (const Triangle& t : mesh.triangles) {
    const Eigen::Vector3d a = mesh.positions[t[0]].cast<double>(), b = mesh.positions[t[1]].cast<double>(),
                          c = mesh.positions[t[2]].cast<double>();
    const int i0 = std::max(0, static_cast<int>(std::floor((std::min({a.x(), b.x(), c.x()}) - lo.x()) / voxel)));
    const int i1 = std::min(nx - 1, static_cast<int>(std::ceil((std::max({a.x(), b.x(), c.x()}) - lo.x()) / voxel)));
    const int j0 = std::max(0, static_cast<int>(std::floor((std::min({a.y(), b.y(), c.y()}) - lo.y()) / voxel)));
    const int j1 = std::min(ny - 1, static_cast<int>(std::ceil((std::max({a.y(), b.y(), c.y()}) - lo.y()) / voxel)));
    const double det = (b.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (b.y() - a.y());
    if (std::abs(det) < 1e-14) continue;
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) {
        const double x = lo.x() + i * voxel + eps, y = lo.y() + j * voxel + eps;
        const double u = ((x - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (y - a.y())) / det;
        const double w = ((b.x() - a.x()) * (y - a.y()) - (x - a.x()) * (b.y() - a.y())) / det;
        if (u < 0 || w < 0 || u + w > 1) continue;
        cross[static_cast<size_t>(j) * nx + i].push_back(a.z() + u * (b.z() - a.z()) + w * (c.z() - a.z()));
      }
  }
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      auto& zs = cross[static_cast<size_t>(j) * nx + i];
      std::sort(zs.begin(), zs.end());
      for (size_t k = 0; k + 1 < zs.size(); k += 2)
        for (int z = 0; z < nz; ++z) {
          const double zc = lo.z() + z * voxel;
          if (zc >= zs[k] && zc < zs[k + 1]) v.set(i, j, z, 1);
        }
    }
  return v;
}

void expectBar(const nlohmann::json& report) {
  const auto& table = report["transitionable"];
  std::cout << transitionTableMarkdown(table) << "\n";
  for (const auto& c : report["clips"]) std::cout << c["name"] << " parts: " << c["frames_by_part_count"].dump() << "\n";
  std::cout << "graph: " << report["graph"].dump() << "\nsearch: " << report["search"].dump() << "\n";
  EXPECT_EQ(report["graph"]["clips"], 5);
  EXPECT_TRUE(report["graph"]["strongly_connected"].get<bool>());
  EXPECT_GE(table["mean_percent"].get<double>(), 24.0);
}

// The fast evaluations (four source points per pass, the coarse pass's bail checked every four
// points) against the plain one-point-at-a-time definition, on real skeletons: the built-in
// actor's mesh voxelised and thinned by the project's skeleton code. Same float operations in
// the same order, so the sums must be identical, not just close.
TEST(LinkMatchActor, FastEvaluationEqualsTheReference) {
  const auto actor = studio::makeBuiltinActor(studio::ActorPlacement{});
  const MatchParams mp;
  std::vector<MatchSkeleton> s;
  const std::pair<const char*, double> poses[] = {{"walk", 0.2}, {"wave", 0.5}, {"crouch", 0.9}, {"jump", 0.4}};
  for (const auto& [motion, t] : poses) {
    s.push_back(prepareForMatch(skeleton::skeletonFromVolume(voxelise(actor->pose(motion, t).mesh, 0.015)), mp));
    ASSERT_TRUE(s.back().valid) << motion;
    ASSERT_GT(s.back().size, 20) << motion;
  }
  constexpr double kDeg = std::numbers::pi / 180;
  for (const auto& a : s)
    for (const auto& b : s) {
      for (int k = 0; k < 72; ++k) {
        const double yaw = (k * 5 + 0.37) * kDeg;
        const double ref = costAtYawReference(a, b, yaw);
        EXPECT_EQ(costAtYaw(a, b, yaw), ref) << "yaw " << yaw;
        // A bail stops the sum above the bail, and never below the reference's full sum.
        const double bail = 0.5 * ref;
        const double stopped = costAtYaw(a, b, yaw, bail);
        EXPECT_GT(stopped, bail);
        EXPECT_LE(stopped, ref);
      }
      if (!matchable(a, b)) continue;
      const SkeletonMatch m = matchSkeletons(a, b, mp);
      ASSERT_TRUE(m.matched);
      // The reported yaw is wrapped into (-pi, pi], so its sine and cosine round differently.
      EXPECT_NEAR(m.cost, costAtYawReference(a, b, m.yaw), 1e-6 * m.cost);
      EXPECT_LE(m.cost, matchSkeletonsBruteForce(a, b, 1 * kDeg).cost * 1.0005 + 1e-6);
    }
}

// Disabled to save test time (about 30 s of CPU) now that the bar is checked on the whole camera
// pipeline (PipelineIntegration.GraphIsStronglyConnectedWithEnoughTransitionableFrames, 52.1 %).
// This proxy needs no cameras; it chose the default threshold (docs/linking.md, section 5) and
// measured 51.9 %. Run it with --gtest_also_run_disabled_tests.
TEST(LinkIntegration, DISABLED_BuiltinActorVoxelisedAndThinned) {
  test::TempDir dir;
  const auto actor = studio::makeBuiltinActor(studio::ActorPlacement{});
  constexpr double kVoxel = 0.01;
  LinkOptions opt;
  size_t invalid = 0;
  for (const char* motion : kMotions) {
    const std::string path = dir.str(std::string(motion) + ".clip");
    ClipWriter w(path, motion, kFps);
    for (int f = 0; f < kFrames; ++f) {
      ClipFrame fr;
      fr.skeleton = skeleton::skeletonFromVolume(voxelise(actor->pose(motion, f / kFps).mesh, kVoxel));
      invalid += fr.skeleton.valid ? 0 : 1;
      fr.timestamp = f / kFps;
      fr.source_frame = f;
      w.append(fr);
    }
    w.finish();
    opt.clips.push_back(path);
  }
  EXPECT_EQ(invalid, 0u);
  opt.out = dir.str("graph");
  const nlohmann::json report = runLink(opt);
  expectBar(report);
  const MotionGraph g = MotionGraph::load(dir.str("graph/graph.json"));
  EXPECT_FALSE(g.transitions.empty());
}

// The same bar through the real cameras-to-clips pipeline runs once, for every stage, in
// tests/runtime/pipeline_integration_test.cc (PipelineIntegration), which runs tools/demo.sh;
// this copy would record and reconstruct the five takes a second time.
TEST(LinkIntegration, DISABLED_StudioPipeline) {
  const std::string capture = test::binDir() + "/capture/mugen-capture";
  const std::string pre = test::binDir() + "/preprocess/mugen-preprocess";
  std::string help_c, help_p;
  test::runCommand(capture + " --help", &help_c);
  test::runCommand(pre + " --help", &help_p);
  if (help_c.find("record") == std::string::npos || help_p.find("reconstruct") == std::string::npos)
    GTEST_SKIP() << "needs `mugen-capture record` (virtual studio) and `mugen-preprocess reconstruct`";
  test::TempDir dir;
  std::string clips;
  for (const char* motion : kMotions) {
    std::string out;
    const std::string take = dir.str(std::string("take_") + motion);
    ASSERT_EQ(test::runCommand(capture + " record --backend sim --actor builtin --motion " + motion + " --frames " +
                                   std::to_string(kFrames) + " --out " + take, &out), 0) << out;
    const std::string clip = dir.str(std::string(motion) + ".clip");
    ASSERT_EQ(test::runCommand(pre + " reconstruct " + take + " --out " + clip, &out), 0) << out;
    clips += " " + clip;
  }
  std::string out;
  ASSERT_EQ(test::runCommand(pre + " link" + clips + " --out " + dir.str("graph") + " --report " + dir.str("r.json"), &out), 0)
      << out;
  expectBar(readJsonFile(dir.str("r.json")));
}

}  // namespace
}  // namespace mugen::link
