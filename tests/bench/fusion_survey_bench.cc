// Segmentation survey: every take of a studio folder (takes/<name>/, recorded by the virtual
// studio with its ground-truth masks, surfaces and joints) reconstructed frame by frame at 1 cm
// with the hard-mask hull and with silhouette-cue fusion (segment_fusion.h), side by side. Per
// take and method: silhouette IoU against the true masks (mean, worst view), truth to hull over
// the true surface some camera sees (mean mm), frames with the human topology and points within
// 4 cm of a true bone (the skeleton from the reconstruction's hook, performer defaults).
//
//   MUGEN_FUSION_STUDIO_DIR=DIR [MUGEN_FUSION_STEP=N] build/tests/bench/fusion_survey_bench
//
// MUGEN_FUSION_STEP takes every Nth frame (default 1); MUGEN_FUSION_VOXEL the voxel size (0.01);
// MUGEN_FUSION_FRACTION, MUGEN_FUSION_ALPHA and MUGEN_FUSION_MIN_HEIGHT override the fusion's
// parameters; MUGEN_FUSION_TAKES=a,b surveys only those takes.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "core/fileio.h"
#include "core/mesh.h"
#include "core/take.h"
#include "preprocess/reconstruct/colour.h"
#include "preprocess/reconstruct/pipeline.h"
#include "preprocess/skeleton/skeleton_from_volume.h"
#include "tests/preprocess/reconstruct/surface_distance.h"
// GCC 12 warns falsely (-Wrestrict) inside scoreSkeleton's string concatenation once inlined.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wrestrict"
#include "tests/preprocess/skeleton/bone_truth.h"
#pragma GCC diagnostic pop

namespace {

namespace fs = std::filesystem;
using namespace mugen;
using namespace mugen::reconstruct;

struct Tally {
  double iou_sum = 0, iou_min = 1;
  size_t iou_n = 0;
  double t2h_sum = 0;
  size_t t2h_n = 0;
  int frames = 0, human = 0;
  size_t points = 0, near = 0;
  void print(const std::string& name, const char* method) const {
    std::printf("%-22s %-7s %3d frames: IoU mean %.4f worst %.4f | truth->hull (seen) %.2f mm | "
                "human %d/%d (%.0f %%) | points within 4 cm %.1f %%\n",
                name.c_str(), method, frames, iou_sum / std::max<size_t>(1, iou_n), iou_min,
                1e3 * t2h_sum / std::max<size_t>(1, t2h_n), human, frames,
                100.0 * human / std::max(1, frames),
                100.0 * double(near) / double(std::max<size_t>(1, points)));
  }
};

FrameInput readInput(const TakeReader& take, uint32_t f) {
  FrameInput in;
  in.frame = f;
  in.timestamp = take.timestamp(f);
  auto set = take.readSet(f);
  for (size_t c = 0; c < set.size(); ++c) {
    in.images.push_back(std::move(*set[c]));
    in.plates.push_back(take.background(c).value_or(Image{}));
  }
  return in;
}

void scoreFrame(const TakeReader& take, uint32_t f, const FrameOutput& out, Tally* t) {
  const Rig& rig = take.rig();
  char name[64];
  std::snprintf(name, sizeof name, "frame_%06u.png", f);
  for (size_t c = 0; c < rig.cameras.size(); ++c) {
    const std::string p = take.dir() + "/ground_truth/masks/" + rig.cameras[c].name + "/" + name;
    if (!fs::exists(p)) continue;
    const double iou = maskIoU(out.silhouettes[c], readMaskPng(p));
    t->iou_sum += iou;
    t->iou_min = std::min(t->iou_min, iou);
    ++t->iou_n;
  }
  const Mesh gt = readPly(take.groundTruthMeshPath(f));
  std::vector<DepthMap> depths;
  for (const Camera& c : rig.cameras) depths.push_back(renderDepth(gt, c, 0.5));
  const test::NearestSurface rec(out.clip_frame.mesh, 0.02);
  for (const auto& p : test::sampleSurface(gt, 5000)) {
    bool seen = false;
    for (size_t c = 0; c < rig.cameras.size() && !seen; ++c)
      seen = visibleIn(depths[c], rig.cameras[c], p, 0.01);
    if (!seen) continue;
    t->t2h_sum += rec.query(p).distance;
    ++t->t2h_n;
  }
  const auto joints =
      skeleton::test::truthJoints(readJsonFile(take.groundTruthJointsPath(f)));
  const auto s = skeleton::test::scoreSkeleton(out.clip_frame.skeleton, joints);
  ++t->frames;
  t->human += s.human_topology;
  t->points += s.points;
  t->near += s.points_near;
}

}  // namespace

int main() {
  const char* root = std::getenv("MUGEN_FUSION_STUDIO_DIR");
  if (!root) {
    std::fprintf(stderr, "fusion_survey_bench: set MUGEN_FUSION_STUDIO_DIR to a folder with takes/\n");
    return 2;
  }
  const int step = std::getenv("MUGEN_FUSION_STEP") ? std::atoi(std::getenv("MUGEN_FUSION_STEP")) : 1;
  ReconstructConfig off;
  off.carve.voxel_size =
      std::getenv("MUGEN_FUSION_VOXEL") ? std::atof(std::getenv("MUGEN_FUSION_VOXEL")) : 0.01;
  ReconstructConfig on = off;
  on.fusion.enabled = true;
  if (const char* v = std::getenv("MUGEN_FUSION_FRACTION")) on.fusion.min_clear_fraction = std::atof(v);
  if (const char* v = std::getenv("MUGEN_FUSION_ALPHA")) on.fusion.ambiguous_alpha = std::atof(v);
  if (const char* v = std::getenv("MUGEN_FUSION_MIN_HEIGHT")) on.fusion.min_height = std::atof(v);
  const char* only = std::getenv("MUGEN_FUSION_TAKES");  // comma-separated names, else all
  const SkeletonHook hook = [](const std::vector<uint8_t>& vol, const std::string& where) {
    return skeleton::skeletonFromVdbStream(vol, skeleton::SkeletonOptions{}, nullptr, where);
  };
  std::vector<fs::path> takes;
  for (const auto& e : fs::directory_iterator(fs::path(root) / "takes"))
    if (e.is_directory() &&
        (!only || ("," + std::string(only) + ",").find("," + e.path().filename().string() + ",") !=
                      std::string::npos))
      takes.push_back(e.path());
  std::sort(takes.begin(), takes.end());
  for (const auto& dir : takes) {
    const TakeReader take(dir.string());
    const Eigen::AlignedBox3d volume = captureVolume(take.rig(), off);
    Tally t_off, t_on;
    for (uint32_t f = 0; f < take.frameCount(); f += std::max(1, step)) {
      const FrameInput in = readInput(take, f);
      scoreFrame(take, f, reconstructFrame(take.rig(), in, off, volume, hook), &t_off);
      const FrameOutput fused = reconstructFrame(take.rig(), in, on, volume, hook);
      scoreFrame(take, f, fused, &t_on);
      std::printf("  %s frame %u: %zu voxels rescued\n", dir.filename().c_str(), f,
                  fused.report.fusion_voxels_rescued);
    }
    t_off.print(dir.filename().string(), "hard");
    t_on.print(dir.filename().string(), "fusion");
    std::fflush(stdout);
  }
  return 0;
}
