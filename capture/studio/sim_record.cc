#include "capture/studio/sim_record.h"

#include <spdlog/spdlog.h>
#include <tbb/task_group.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <memory>
#include <optional>

#include "capture/studio/renderer.h"
#include "capture/studio/rig_builder.h"
#include "core/error.h"
#include "core/fileio.h"
#include "core/mesh.h"
#include "core/progress.h"
#include "core/report.h"
#include "core/take.h"

namespace mugen::studio {

namespace fs = std::filesystem;

namespace {

std::string frameName(uint32_t frame, const char* ext) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "frame_%06u.%s", frame, ext);
  return buf;
}

nlohmann::json jointsJson(const PosedActor& a, uint32_t frame, double t) {
  nlohmann::json joints = nlohmann::json::array();
  for (size_t i = 0; i < a.joints.size(); ++i) {
    const Eigen::Vector3d& p = a.joint_positions.at(i);
    joints.push_back({{"name", a.joints[i].name},
                      {"parent", a.joints[i].parent},
                      {"position", {p.x(), p.y(), p.z()}}});
  }
  return {{"format", "mugen.ground_truth.joints"},
          {"version", 1},
          {"frame", frame},
          {"time_s", t},
          {"units", "metres, world frame (+Z up)"},
          {"joints", joints}};
}

// PNG through a temporary name, as every output.
void writeMaskPng(const std::string& path, const Image& mask) {
  std::vector<uint8_t> png;
  const cv::Mat m(mask.height, mask.width, CV_8UC1, const_cast<uint8_t*>(mask.data.data()));
  MUGEN_CHECK(cv::imencode(".png", m, png, {cv::IMWRITE_PNG_COMPRESSION, 1}), path,
              "PNG encoding failed");
  writeFileAtomic(path, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
}

Eigen::AlignedBox3d meshBounds(const Mesh& m) {
  Eigen::AlignedBox3d b;
  for (const auto& p : m.positions) b.extend(p.cast<double>());
  return b;
}

}  // namespace

std::string groundTruthMaskPath(const std::string& take_dir, const std::string& camera,
                                uint32_t frame) {
  return (fs::path(take_dir) / "ground_truth" / "masks" / camera / frameName(frame, "png"))
      .string();
}

std::string groundTruthLitMeshPath(const std::string& take_dir, uint32_t frame) {
  return (fs::path(take_dir) / "ground_truth" / "lit" / frameName(frame, "ply")).string();
}

nlohmann::json toJson(const SimRecordResult& r) {
  return {{"frame_sets", r.frame_sets},
          {"cameras", r.cameras},
          {"frames", r.frame_sets * r.cameras},
          {"seconds", r.seconds},
          {"render_seconds", r.render_seconds},
          {"frame_sets_per_second", r.frame_sets_per_second},
          {"frames_per_second", r.frame_sets_per_second * r.cameras},
          {"actor_height_m", {{"min", r.min_height_m}, {"max", r.max_height_m}}}};
}

Rig scaleRigImages(Rig rig, double scale) {
  MUGEN_CHECK(std::isfinite(scale) && scale > 0 && scale <= 4, "record --image-scale",
              "scale " << scale << " is not in (0, 4]");
  if (scale == 1) return rig;
  for (Camera& c : rig.cameras) {
    const int w = static_cast<int>(std::lround(c.width * scale));
    const int h = static_cast<int>(std::lround(c.height * scale));
    MUGEN_CHECK(w > 0 && h > 0, "record --image-scale",
                "camera " << c.name << " (" << c.width << " x " << c.height << ") would have no pixels at scale " << scale);
    const double sw = static_cast<double>(w) / c.width, sh = static_cast<double>(h) / c.height;
    c.width = w;
    c.height = h;
    // Pixel centres sit at integer coordinates: the image edge (-0.5) stays the edge.
    c.fx *= sw;
    c.fy *= sh;
    c.cx = (c.cx + 0.5) * sw - 0.5;
    c.cy = (c.cy + 0.5) * sh - 0.5;
  }
  return rig;
}

namespace {

void checkSimOptions(const SimRecordOptions& o) {
  MUGEN_CHECK(o.frames >= 1, "record --frames", "needs at least one frame set");
  MUGEN_CHECK(std::isfinite(o.fps) && o.fps > 0 && o.fps <= 1000, "record --fps",
              "frame rate " << o.fps << " is not in (0, 1000]");
  MUGEN_CHECK(std::isfinite(o.start_s) && o.start_s >= 0, "record --start",
              "start time " << o.start_s << " s must be >= 0");
  MUGEN_CHECK(!o.out_dir.empty(), "record --out", "needs the take folder to create");
  MUGEN_CHECK(!o.rig_path.empty(), "record --rig", "needs the rig (rig.json) to film through");
}

void checkMotion(const Actor& actor, const SimRecordOptions& o) {
  bool known = false;
  std::string names;
  for (const MotionInfo& m : actor.motions()) {
    known |= m.name == o.motion;
    names += (names.empty() ? "" : ", ") + m.name;
  }
  MUGEN_CHECK(known, "actor " + o.actor,
              "unknown motion '" << o.motion << "'; its motions are: " << names);
}

// The rig must see the actor's first pose (a warning when it leaves the capture volume).
void checkFirstPose(const PosedActor& first, const Rig& rig, const SimRecordOptions& o) {
  if (rig.capture_volume) {
    const Eigen::AlignedBox3d b = meshBounds(first.mesh);
    if (!rig.capture_volume->contains(b))
      spdlog::warn("actor {} leaves the capture volume of {} in its first pose", o.actor,
                   o.rig_path);
  } else {
    checkRigSeesBox(rig, meshBounds(first.mesh), o.rig_path + " (no capture_volume: the actor)");
  }
}

// One rendered frame set on its way to the take.
struct SimFrame {
  PosedActor posed;
  std::vector<CameraView> views;
};

// Frame set i at time t: the images, the ground-truth mesh (and its lit colours), the joints
// and the masks.
// With lossy video the degraded frames go to the encoders and reach the take after the loop.
void writeSimFrame(TakeWriter& writer, StudioRenderer& renderer, const SimRecordOptions& o,
                   const DegradeOptions& d, LossyVideo* lossy, const Rig& rig, const fs::path& gt,
                   uint32_t i, double t, SimFrame& frame) {
  std::vector<std::optional<Image>> images;
  for (size_t c = 0; c < frame.views.size(); ++c) {
    Image& img = frame.views[c].color;
    if (degrades(d)) degradeImage(&img, d, c, i, t);
    if (lossy)
      lossy->write(c, img);
    else
      images.emplace_back(std::move(img));
  }
  if (!lossy) writer.writeSet(i, t, images);
  writePly((gt / frameName(i, "ply")).string(), frame.posed.mesh);
  // The same surface in the colours the cameras record: what a reconstruction from
  // these pictures can be held to (the albedo above is what it cannot separate from light).
  if (o.lit_ground_truth) {
    std::vector<Rgb> lit_colours = renderer.litActorColours(frame.posed);
    Mesh lit = std::move(frame.posed.mesh);
    lit.colors = std::move(lit_colours);
    writePly(groundTruthLitMeshPath(o.out_dir, i), lit);
  }
  writeJsonAtomic((gt / frameName(i, "json")).string(), jointsJson(frame.posed, i, t));
  if (o.masks)
    for (size_t c = 0; c < frame.views.size(); ++c)
      writeMaskPng(groundTruthMaskPath(o.out_dir, rig.cameras[c].name, i), frame.views[c].mask);
}

// The options' degradation, with the renderer's noise moved after the blur when there is one.
DegradeOptions degradeOptions(const SimRecordOptions& o, const Rig& rig, double* render_noise) {
  DegradeOptions d = o.degrade;
  d.seed = o.seed;
  d.noise_sigma = o.noise_sigma;
  checkDegradeOptions(d, rig);
  *render_noise = d.blur_sigma_px > 0 ? 0 : o.noise_sigma;
  if (*render_noise > 0) d.noise_sigma = 0;
  return d;
}

// The lossy videos decoded in order: frame set i is every camera's i-th decoded frame.
void writeLossySets(TakeWriter& writer, LossyVideo& lossy, const SimRecordOptions& o, size_t cameras) {
  lossy.finishWriting();
  for (uint32_t i = 0; i < o.frames; ++i) {
    std::vector<std::optional<Image>> images;
    for (size_t c = 0; c < cameras; ++c) images.emplace_back(lossy.read(c));
    writer.writeSet(i, o.start_s + i / o.fps, images);
  }
}

}  // namespace

SimRecordResult recordSimTake(const SimRecordOptions& o) {
  Stopwatch total;
  checkSimOptions(o);

  const Rig rig = scaleRigImages(Rig::load(o.rig_path), o.image_scale);
  rig.validate(o.rig_path);
  MUGEN_CHECK(!rig.cameras.empty(), o.rig_path, "the rig has no cameras");
  // The cameras must see the whole capture volume; without one in the rig, the actor's
  // first pose is what they must see (checked below).
  if (rig.capture_volume) checkRigSeesVolume(rig, *rig.capture_volume, o.rig_path);

  const std::unique_ptr<Actor> actor = loadActor(o.actor, o.placement);
  checkMotion(*actor, o);
  const PosedActor first = actor->pose(o.motion, o.start_s);
  checkFirstPose(first, rig, o);

  const TakeInfo info = simTakeInfo(rig, o.fps);

  double render_noise = 0;
  const DegradeOptions degrade = degradeOptions(o, rig, &render_noise);
  StudioRenderer renderer(rig, {.samples = o.samples, .noise_sigma = render_noise, .seed = o.seed});
  TakeWriter writer(o.out_dir, rig, info, {.encoding = o.encoding});
  const fs::path gt = fs::path(o.out_dir) / "ground_truth";
  // The encoders' files live in the take folder while recording and are removed after.
  std::optional<LossyVideo> lossy;
  SimRecordResult result;
  result.cameras = rig.cameras.size();
  result.min_height_m = 1e9;
  // Posing the next frame and writing the last one overlap with rendering, which must stay
  // on this thread (the GL context is current here). Outputs do not depend on the overlap.
  // Declared before the tasks' group so that they outlive every task (the catch waits).
  std::optional<PosedActor> next;
  std::exception_ptr write_error;
  tbb::task_group pose_tasks, write_tasks;
  try {
    fs::create_directories(gt);
    if (o.lit_ground_truth) fs::create_directories(gt / "lit");
    if (o.masks)
      for (const Camera& c : rig.cameras) fs::create_directories(gt / "masks" / c.name);
    for (size_t c = 0; c < rig.cameras.size(); ++c) {
      Image plate = renderer.renderBackground(c);
      if (degrades(degrade)) degradePlate(&plate, degrade, c, o.start_s);
      if (degrade.lossy_video)
        plate = h264RoundTrip(plate, (fs::path(o.out_dir) / "lossy").string(), rig.cameras[c].name);
      writer.writeBackground(c, plate);
    }
    if (degrade.lossy_video) lossy.emplace((fs::path(o.out_dir) / "lossy").string(), rig, o.fps);

    std::optional<Progress> progress;
    if (o.progress) progress.emplace("record " + o.motion, o.frames);
    next = first;
    for (uint32_t i = 0; i < o.frames; ++i) {
      pose_tasks.wait();
      PosedActor posed = std::move(*next);
      next.reset();
      const double t = o.start_s + i / o.fps;
      if (i + 1 < o.frames)
        pose_tasks.run([&, i] { next = actor->pose(o.motion, o.start_s + (i + 1) / o.fps); });
      Stopwatch render_clock;
      std::vector<CameraView> views = renderer.render(posed, i, o.masks);
      result.render_seconds += render_clock.seconds();
      const Eigen::AlignedBox3d b = meshBounds(posed.mesh);
      result.min_height_m = std::min(result.min_height_m, b.max().z() - b.min().z());
      result.max_height_m = std::max(result.max_height_m, b.max().z() - b.min().z());

      write_tasks.wait();
      if (write_error) std::rethrow_exception(write_error);
      // TBB runs the task as a const functor: the frame's data travels behind a pointer.
      auto frame = std::make_shared<SimFrame>(SimFrame{std::move(posed), std::move(views)});
      write_tasks.run([&, i, t, frame] {
        try {
          writeSimFrame(writer, renderer, o, degrade, lossy ? &*lossy : nullptr, rig, gt, i, t,
                        *frame);
        } catch (...) {
          write_error = std::current_exception();
        }
      });
      if (progress) progress->tick();
    }
    pose_tasks.wait();
    write_tasks.wait();
    if (write_error) std::rethrow_exception(write_error);
    if (lossy) {
      writeLossySets(writer, *lossy, o, rig.cameras.size());
      lossy.reset();
      fs::remove_all(fs::path(o.out_dir) / "lossy");
    }
    if (progress) progress->finish();
    writer.finish("complete");
  } catch (const std::exception& e) {
    // No task may touch the writer or the frame data once we leave.
    for (tbb::task_group* g : {&pose_tasks, &write_tasks}) {
      try {
        g->wait();
      } catch (...) {
      }
    }
    try {
      writer.finish("aborted", e.what());
    } catch (...) {
    }
    lossy.reset();
    std::error_code ec;
    fs::remove_all(fs::path(o.out_dir) / "lossy", ec);
    throw;
  }
  result.frame_sets = o.frames;
  result.seconds = total.seconds();
  result.frame_sets_per_second = o.frames / std::max(result.seconds, 1e-9);
  return result;
}

TakeInfo simTakeInfo(const Rig& rig, double fps) {
  TakeInfo info;
  info.source = "sim";
  info.fps = fps;
  info.has_ground_truth = true;
  for (const Camera& c : rig.cameras) {
    TakeCamera tc;
    tc.name = c.name;
    tc.serial = "sim:" + c.name;
    tc.width = c.width;
    tc.height = c.height;
    tc.format = PixelFormat::kRgb8;
    info.cameras.push_back(tc);
  }
  return info;
}

}  // namespace mugen::studio
