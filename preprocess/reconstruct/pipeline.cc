#include "preprocess/reconstruct/pipeline.h"

#include <spdlog/spdlog.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_pipeline.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <exception>
#include <filesystem>
#include <memory>

#include "core/error.h"
#include "core/progress.h"
#include "core/report.h"
#include "core/take.h"
#include "preprocess/reconstruct/carve.h"
#include "preprocess/reconstruct/colour.h"
#include "preprocess/reconstruct/segment.h"
#include "preprocess/reconstruct/segment_fusion.h"
#include "preprocess/reconstruct/surface.h"
#include "preprocess/reconstruct/take_input.h"
#include "preprocess/reconstruct/volume.h"

namespace mugen::reconstruct {
namespace {

nlohmann::json boxJson(const Eigen::AlignedBox3d& b) {
  return {{"min", {b.min().x(), b.min().y(), b.min().z()}},
          {"max", {b.max().x(), b.max().y(), b.max().z()}}};
}

}  // namespace

nlohmann::json FrameReport::toJson() const {
  nlohmann::json j = {{"frame", frame},
          {"timings_ms",
           {{"segment", timings.segment_s * 1e3},
            {"carve", timings.carve_s * 1e3},
            {"surface", timings.surface_s * 1e3},
            {"colour", timings.colour_s * 1e3},
            {"skeleton", timings.skeleton_s * 1e3},
            {"encode", timings.encode_s * 1e3}}},
          {"foreground_px", foreground_px},
          {"cells_tested", cells_tested},
          {"voxels_tested", voxels_tested},
          {"voxels", voxels},
          {"vertices", vertices},
          {"triangles", triangles},
          {"components", components},
          {"components_removed", components_removed},
          {"closed", closed},
          {"vertices_seen", vertices_seen},
          {"vertices_refined", vertices_refined},
          {"vertices_filled", vertices_filled},
          {"skeleton_valid", skeleton_valid}};
  if (!fusion_restored_px.empty())
    j["fusion"] = {{"voxels_rescued", fusion_voxels_rescued}, {"restored_px", fusion_restored_px}};
  return j;
}

Eigen::AlignedBox3d captureVolume(const Rig& rig, const ReconstructConfig& config) {
  if (config.carve.capture_volume) return *config.carve.capture_volume;
  MUGEN_CHECK(rig.capture_volume.has_value(), "rig " + rig.name,
              "no capture volume: the rig has none and the config sets no "
              "carve.capture_volume");
  return *rig.capture_volume;
}

namespace {

// The config's capture volume, else the rig's, else one derived from the cameras and the take's
// silhouettes (volume.h). *info gets "source" and, when derived, "derived".
Eigen::AlignedBox3d takeCaptureVolume(const TakeReader& take, const Rig& rig,
                                      const ReconstructConfig& config,
                                      const std::vector<Image>& plates, nlohmann::json* info) {
  if (config.carve.capture_volume || rig.capture_volume) {
    (*info)["source"] = config.carve.capture_volume ? "config" : "rig";
    return captureVolume(rig, config);
  }
  Stopwatch sw;
  const DerivedVolume d = deriveCaptureVolume(
      rig.cameras, config.carve, take.frameCount(), [&](uint32_t f) {
        return segmentFrame(rig, readFrame(take, rig, config, plates, f), config, nullptr);
      });
  const auto& b = d.box;
  spdlog::info("capture volume derived from the cameras and {} frames: [{:.3f}, {:.3f}, {:.3f}] "
               "to [{:.3f}, {:.3f}, {:.3f}] m ({:.1f} s)",
               d.frames_sampled.size(), b.min().x(), b.min().y(), b.min().z(), b.max().x(),
               b.max().y(), b.max().z(), sw.seconds());
  (*info)["source"] = "derived";
  (*info)["derived"] = d.toJson();
  (*info)["derived"]["seconds"] = sw.seconds();
  return d.box;
}

// The size one pixel covers at the capture volume's centre, per camera (distance / focal
// length); the median over the cameras is what the footage resolves.
double pixelFootprint(const Rig& rig, const Eigen::AlignedBox3d& volume) {
  std::vector<double> f;
  for (const Camera& c : rig.cameras) {
    const double z = (c.cam_from_world * volume.center()).z();
    if (z > 0) f.push_back(z / std::max(c.fx, c.fy));
  }
  if (f.empty()) return 0;
  std::nth_element(f.begin(), f.begin() + f.size() / 2, f.end());
  return f[f.size() / 2];
}

}  // namespace

void parseFrameRange(const std::string& text, uint32_t* first, std::optional<uint32_t>* end) {
  auto number = [&](const std::string& s) -> uint32_t {
    MUGEN_CHECK(!s.empty() && s.find_first_not_of("0123456789") == std::string::npos &&
                    s.size() < 10,
                "--frames", "expected A:B, A: or A with non-negative integers, got \"" << text
                                                                                        << "\"");
    return static_cast<uint32_t>(std::stoul(s));
  };
  const size_t colon = text.find(':');
  if (colon == std::string::npos) {
    *first = number(text);
    *end = *first + 1;
    return;
  }
  const std::string a = text.substr(0, colon), b = text.substr(colon + 1);
  *first = a.empty() ? 0 : number(a);
  if (b.empty()) {
    end->reset();
  } else {
    *end = number(b);
    MUGEN_CHECK(**end > *first, "--frames", "empty range \"" << text << "\"");
  }
}

std::vector<Mask> segmentFrame(const Rig& rig, const FrameInput& in,
                               const ReconstructConfig& config,
                               std::vector<size_t>* foreground_px) {
  const size_t nc = rig.cameras.size();
  MUGEN_CHECK(in.images.size() == nc && in.plates.size() == nc &&
                  (in.masks.empty() || in.masks.size() == nc),
              frameWhere(in.frame),
              nc << " cameras but " << in.images.size() << " images, " << in.plates.size()
                 << " plates and " << in.masks.size() << " masks");
  std::vector<Mask> silhouettes(nc);
  std::vector<size_t> fg(nc, 0);
  tbb::parallel_for(size_t{0}, nc, [&](size_t c) {
    const Camera& cam = rig.cameras[c];
    const SegmentParams& sp = config.segmentFor(cam.name);
    const std::string where = cameraWhere(in.frame, cam.name);
    SegmentStats ss;
    if (sp.method == SegmentParams::Method::kMask) {
      MUGEN_CHECK(!in.masks.empty() && !in.masks[c].empty(), where,
                  "segmentation method \"mask\" but the take has no masks for this camera");
      silhouettes[c] = silhouetteFromMask(in.masks[c], cam.width, cam.height, where, &ss);
    } else {
      const Image* plate = in.plates[c].empty() ? nullptr : &in.plates[c];
      silhouettes[c] = segment(in.images[c], plate, sp, where, &ss);
    }
    fg[c] = ss.foreground_px;
  });
  if (foreground_px) *foreground_px = fg;
  return silhouettes;
}

FrameOutput reconstructFrame(const Rig& rig, const FrameInput& in, const ReconstructConfig& config,
                             const Eigen::AlignedBox3d& volume, const SkeletonHook& skeleton) {
  FrameOutput out;
  FrameReport& rep = out.report;
  rep.frame = in.frame;

  Stopwatch sw;
  out.silhouettes = segmentFrame(rig, in, config, &rep.foreground_px);
  rep.timings.segment_s = sw.seconds();

  Stopwatch sw_carve;
  if (config.fusion.enabled) {
    FusionStats fs;
    out.silhouettes = fuseFrameSilhouettes(rig, in.images, in.plates, config, out.silhouettes,
                                           volume, &fs);
    rep.fusion_voxels_rescued = fs.voxels_rescued;
    rep.fusion_restored_px = fs.restored_px;
  }
  CarveStats cs;
  auto hull = carveHull(rig.cameras, out.silhouettes, volume, config.carve, &cs);
  rep.cells_tested = cs.cells_tested;
  rep.voxels_tested = cs.voxels_tested;
  rep.voxels = cs.voxels_kept;
  rep.timings.carve_s = sw_carve.seconds();

  Stopwatch sw_surface;
  SurfaceStats ss;
  Mesh mesh = hullToMesh(*hull, config.surface, &ss);
  if (config.surface.refine_to_silhouettes)
    rep.vertices_refined = refineToSilhouettes(&mesh, rig.cameras, out.silhouettes, config.carve.voxel_size);
  rep.vertices = ss.vertices;
  rep.triangles = ss.triangles;
  rep.components = ss.components_found - ss.components_removed;
  rep.components_removed = ss.components_removed;
  rep.closed = ss.closed;
  rep.timings.surface_s = sw_surface.seconds();

  Stopwatch sw_colour;
  ColourStats cols;
  colourMesh(&mesh, rig.cameras, in.images, config.colour, config.carve.voxel_size, &cols, &out.silhouettes);
  rep.vertices_seen = cols.seen;
  rep.vertices_filled = cols.filled;
  rep.timings.colour_s = sw_colour.seconds();

  Stopwatch sw_encode;
  ClipFrame& cf = out.clip_frame;
  cf.volume = hullToBytes(*hull);
  cf.mesh = std::move(mesh);
  cf.source_frame = in.frame;
  cf.timestamp = in.timestamp;
  rep.timings.encode_s = sw_encode.seconds();

  Stopwatch sw_skel;
  if (skeleton && hull->activeVoxelCount() > 0) {
    try {
      cf.skeleton = skeleton(cf.volume, frameWhere(in.frame));
    } catch (const Error& e) {
      // A frame whose thinning fails still has its mesh; it just cannot be linked.
      spdlog::warn("{}: no skeleton: {}", frameWhere(in.frame), e.what());
      cf.skeleton = Skeleton{};
      cf.skeleton.valid = false;
    }
  } else {
    cf.skeleton = Skeleton{};
    cf.skeleton.valid = false;
  }
  rep.skeleton_valid = cf.skeleton.valid;
  rep.timings.skeleton_s = sw_skel.seconds();
  return out;
}

namespace {

// What the frames of a take add up to, in take order.
struct TakeTally {
  nlohmann::json frames = nlohmann::json::array(), skipped = nlohmann::json::array();
  FrameTimings sum;
  size_t closed_frames = 0, single_component_frames = 0;
};

// Everything the frame pipeline reads, fixed for the whole take.
struct TakeContext {
  const TakeReader& take;
  const Rig& rig;
  const ReconstructConfig& config;
  const std::vector<Image>& plates;
  const Eigen::AlignedBox3d& volume;
  const ReconstructOptions& opt;
  const SkeletonHook& skeleton;
};

struct FrameItem {
  uint32_t frame = 0;
  std::unique_ptr<FrameOutput> out;
  std::string error;  // set when the frame failed
};

// Reads and reconstructs one frame (and writes its masks when asked); errors are kept in the
// item, for the serial stage to fail or skip in take order.
std::shared_ptr<FrameItem> reconstructItem(const TakeContext& ctx, uint32_t f) {
  auto item = std::make_shared<FrameItem>();
  item->frame = f;
  try {
    const FrameInput in = readFrame(ctx.take, ctx.rig, ctx.config, ctx.plates, f);
    item->out = std::make_unique<FrameOutput>(
        reconstructFrame(ctx.rig, in, ctx.config, ctx.volume, ctx.skeleton));
    if (!ctx.opt.masks_dir.empty()) {
      char dir[32];
      std::snprintf(dir, sizeof dir, "frame_%06u", f);
      const auto d = std::filesystem::path(ctx.opt.masks_dir) / dir;
      std::filesystem::create_directories(d);
      for (size_t c = 0; c < ctx.rig.cameras.size(); ++c)
        writeMaskPng((d / (ctx.rig.cameras[c].name + ".png")).string(),
                     item->out->silhouettes[c]);
    }
  } catch (const Error& e) {
    // Takes' own errors already name frame and camera; ours do too.
    item->error = e.what();
    item->out.reset();
  } catch (const std::exception& e) {
    item->error = frameWhere(f) + ": " + e.what();
    item->out.reset();
  }
  return item;
}

// In take order: a failed frame stops the run ("fail") or is listed ("skip"); a good one is
// appended to the clip and tallied.
void collectItem(const TakeContext& ctx, const FrameItem& item, ClipWriter* writer,
                 TakeTally* tally) {
  if (!item.error.empty()) {
    if (ctx.config.on_error == ReconstructConfig::OnError::kFail)
      throw Error(frameWhere(item.frame), item.error + " (config on_error \"skip\" would skip it)");
    spdlog::warn("skipping {}: {}", frameWhere(item.frame), item.error);
    tally->skipped.push_back({{"frame", item.frame}, {"error", item.error}});
    return;
  }
  const FrameReport& r = item.out->report;
  writer->append(item.out->clip_frame);
  tally->frames.push_back(r.toJson());
  FrameTimings& sum = tally->sum;
  sum.segment_s += r.timings.segment_s;
  sum.carve_s += r.timings.carve_s;
  sum.surface_s += r.timings.surface_s;
  sum.colour_s += r.timings.colour_s;
  sum.skeleton_s += r.timings.skeleton_s;
  sum.encode_s += r.timings.encode_s;
  tally->closed_frames += r.closed;
  tally->single_component_frames += r.components == 1;
}

// Frames [first, end) through a TBB pipeline: read and reconstruct in parallel, collect in order.
// An error in the serial stage is kept and rethrown after the pipeline has drained, rather than
// thrown through it: a throw would cancel the pipeline's task group, and with it the parallel
// loops inside the frames still in flight, which would then run on half-built data.
void runFrames(const TakeContext& ctx, uint32_t first, uint32_t end, int threads,
               Progress* progress, ClipWriter* writer, TakeTally* tally) {
  tbb::task_arena arena(threads);
  std::exception_ptr failure;
  std::atomic<bool> stop{false};
  arena.execute([&] {
    uint32_t next = first;
    tbb::parallel_pipeline(
        static_cast<size_t>(std::max(2, threads)),
        tbb::make_filter<void, uint32_t>(tbb::filter_mode::serial_in_order,
                                         [&](tbb::flow_control& fc) -> uint32_t {
                                           if (next >= end || stop.load()) {
                                             fc.stop();
                                             return 0;
                                           }
                                           return next++;
                                         }) &
            tbb::make_filter<uint32_t, std::shared_ptr<FrameItem>>(
                tbb::filter_mode::parallel,
                [&](uint32_t f) { return reconstructItem(ctx, f); }) &
            tbb::make_filter<std::shared_ptr<FrameItem>, void>(
                tbb::filter_mode::serial_in_order, [&](std::shared_ptr<FrameItem> item) {
                  if (failure) return;
                  try {
                    if (progress) progress->tick();
                    collectItem(ctx, *item, writer, tally);
                  } catch (...) {
                    failure = std::current_exception();
                    stop = true;
                  }
                }));
  });
  if (failure) std::rethrow_exception(failure);
}

nlohmann::json takeReport(const TakeContext& ctx, const nlohmann::json& volume_json,
                          uint32_t first, uint32_t end, int threads, const ClipWriter& writer,
                          const TakeTally& tally, double seconds) {
  const ReconstructConfig& config = ctx.config;
  const FrameTimings& sum = tally.sum;
  const double n = static_cast<double>(writer.framesWritten());
  nlohmann::json report = {
      {"command", "reconstruct"},
      {"take", ctx.opt.take_dir},
      {"out", ctx.opt.out_path},
      {"threads", threads},
      {"voxel_size", config.carve.voxel_size},
      {"capture_volume", boxJson(ctx.volume)},
      {"capture_volume_source", volume_json["source"]},
      {"cameras", ctx.rig.cameras.size()},
      {"frames_requested", end - first},
      {"frames_written", writer.framesWritten()},
      {"frames_skipped", tally.skipped.size()},
      {"skipped", tally.skipped},
      {"frames_closed", tally.closed_frames},
      {"frames_single_component", tally.single_component_frames},
      {"mean_ms_per_frame",
       {{"segment", sum.segment_s / n * 1e3},
        {"carve", sum.carve_s / n * 1e3},
        {"surface", sum.surface_s / n * 1e3},
        {"colour", sum.colour_s / n * 1e3},
        {"skeleton", sum.skeleton_s / n * 1e3},
        {"encode", sum.encode_s / n * 1e3}}},
      {"total_s", seconds},
      {"config", config.toJson()},
      {"frames", tally.frames}};
  if (volume_json.contains("derived")) report["capture_volume_derived"] = volume_json["derived"];
  const double footprint = pixelFootprint(ctx.rig, ctx.volume);
  report["pixel_footprint_m"] = footprint;
  if (footprint > config.carve.voxel_size) {
    const std::string w = fmt::format(
        "the voxel ({:.4f} m) is finer than the cameras' pixel footprint at the capture volume's "
        "centre ({:.4f} m, median over the cameras): the footage supports voxels of about "
        "{:.4f} m; finer ones carve the silhouettes' pixel staircase",
        config.carve.voxel_size, footprint, footprint);
    spdlog::warn("{}", w);
    report["warnings"] = nlohmann::json::array({w});
  }
  return report;
}

}  // namespace

nlohmann::json reconstructTake(const ReconstructOptions& opt, const ReconstructConfig& config_in,
                               const SkeletonHook& skeleton) {
  Stopwatch total;
  ReconstructConfig config = config_in;
  if (opt.voxel_size) {
    MUGEN_CHECK(*opt.voxel_size > 0, "--voxel-size", "must be positive, is " << *opt.voxel_size);
    config.carve.voxel_size = *opt.voxel_size;
  }
  MUGEN_CHECK(!opt.out_path.empty(), "--out", "no output clip given");
  TakeReader take(opt.take_dir);
  const Rig rig = alignRig(take);
  useTakeMasks(take, rig, &config);
  const uint32_t n_frames = take.frameCount();
  const uint32_t first = opt.first_frame;
  const uint32_t end = opt.end_frame ? *opt.end_frame : n_frames;
  MUGEN_CHECK(first < end && end <= n_frames, "--frames",
              "range " << first << ":" << end << " outside the take's " << n_frames << " frames");

  const std::vector<Image> plates = readPlates(take, rig, config);
  nlohmann::json volume_json;
  const Eigen::AlignedBox3d volume = takeCaptureVolume(take, rig, config, plates, &volume_json);
  if (!opt.masks_dir.empty()) std::filesystem::create_directories(opt.masks_dir);

  ClipWriter writer(opt.out_path, std::filesystem::path(opt.take_dir).filename().string(),
                    take.info().fps);
  const int threads = opt.threads > 0 ? opt.threads : tbb::this_task_arena::max_concurrency();
  std::unique_ptr<Progress> progress;
  if (opt.progress) progress = std::make_unique<Progress>("reconstruct", end - first);
  const TakeContext ctx{take, rig, config, plates, volume, opt, skeleton};
  TakeTally tally;
  runFrames(ctx, first, end, threads, progress.get(), &writer, &tally);
  if (progress) progress->finish();
  MUGEN_CHECK(writer.framesWritten() > 0, opt.take_dir,
              "no frame could be reconstructed (" << tally.skipped.size() << " skipped)");
  writer.finish();
  return takeReport(ctx, volume_json, first, end, threads, writer, tally, total.seconds());
}

}  // namespace mugen::reconstruct
