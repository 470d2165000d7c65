#include "preprocess/reconstruct/follow.h"

#include <spdlog/spdlog.h>
#include <sys/resource.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <thread>

#include "core/clip.h"
#include "core/error.h"
#include "core/fileio.h"
#include "core/progress.h"
#include "core/report.h"
#include "core/take.h"
#include "core/take_layout.h"
#include "preprocess/reconstruct/take_input.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace mugen::reconstruct {

namespace {

double nowS() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// The growing take and its snapshot folder (removed at the end).
class GrowingTake {
 public:
  GrowingTake(std::string dir, std::string snap) : dir_(std::move(dir)), snap_(std::move(snap)) {}
  ~GrowingTake() {
    std::error_code ec;
    fs::remove_all(snap_, ec);
  }

  // take.json as it is now; false while it does not exist yet.
  bool poll(json* info) const {
    const fs::path tj = fs::path(dir_) / "take.json";
    if (!fs::exists(tj)) return false;
    *info = readJsonFile(tj.string());
    return true;
  }

  // Frame sets whose index entries are whole in the file now.
  uint32_t committed(size_t cameras) const {
    std::error_code ec;
    const uint64_t size = fs::file_size(fs::path(dir_) / "frames" / "index.wal", ec);
    if (ec || size < take_detail::kWalHeaderSize) return 0;
    return static_cast<uint32_t>((size - take_detail::kWalHeaderSize) / take_detail::walEntrySize(cameras));
  }

  // A finished-take view of the first `sets` frame sets.
  std::unique_ptr<TakeReader> open(json info, uint32_t sets) {
    if (!made_) makeLinks();
    const size_t cams = info.at("cameras").size();
    const std::vector<uint8_t> wal = readFileBytes((fs::path(dir_) / "frames" / "index.wal").string());
    const uint64_t bytes = take_detail::kWalHeaderSize + sets * take_detail::walEntrySize(cams);
    MUGEN_CHECK(wal.size() >= bytes, dir_ + "/frames/index.wal", "shorter than its " << sets << " committed sets");
    writeFileAtomic((fs::path(snap_) / "frames" / "index.wal").string(),
                    std::string_view(reinterpret_cast<const char*>(wal.data()), bytes));
    info["status"] = "complete";
    info["frame_count"] = sets;
    writeJsonAtomic((fs::path(snap_) / "take.json").string(), info);
    return std::make_unique<TakeReader>(snap_);
  }

 private:
  // Everything but take.json and the index is the take's own, linked.
  void makeLinks() {
    fs::create_directories(fs::path(snap_) / "frames");
    for (const auto& e : fs::directory_iterator(dir_)) {
      const std::string name = e.path().filename().string();
      if (name == "take.json" || name == "frames") continue;
      fs::create_symlink(fs::absolute(e.path()), fs::path(snap_) / name);
    }
    for (const auto& e : fs::directory_iterator(fs::path(dir_) / "frames"))
      if (e.path().filename() != "index.wal")
        fs::create_symlink(fs::absolute(e.path()), fs::path(snap_) / "frames" / e.path().filename());
    made_ = true;
  }

  std::string dir_, snap_;
  bool made_ = false;
};

// The follower's state across batches.
struct Follow {
  Rig rig;
  std::vector<Image> plates;
  Eigen::AlignedBox3d volume;
  ReconstructConfig config;
  std::unique_ptr<ClipWriter> writer;
  uint32_t done = 0;
  json frames = json::array(), skipped = json::array();
  FrameTimings sum;
  uint32_t max_behind = 0;
};

// Reconstructs frames [f.done, end) of `take` in parallel and appends them in order.
void reconstructBatch(const TakeReader& take, uint32_t end, const SkeletonHook& skeleton, tbb::task_arena& arena,
                      Follow* f) {
  const uint32_t n = end - f->done;
  std::vector<std::unique_ptr<FrameOutput>> outs(n);
  std::vector<std::string> errors(n);
  arena.execute([&] {
    tbb::parallel_for(uint32_t{0}, n, [&](uint32_t k) {
      const uint32_t frame = f->done + k;
      try {
        outs[k] = std::make_unique<FrameOutput>(
            reconstructFrame(f->rig, readFrame(take, f->rig, f->config, f->plates, frame), f->config, f->volume, skeleton));
      } catch (const std::exception& e) {
        errors[k] = e.what();
      }
    });
  });
  for (uint32_t k = 0; k < n; ++k) {
    const uint32_t frame = f->done + k;
    if (!outs[k]) {
      if (f->config.on_error == ReconstructConfig::OnError::kFail)
        throw Error("frame " + std::to_string(frame), errors[k] + " (config on_error \"skip\" would skip it)");
      spdlog::warn("skipping frame {}: {}", frame, errors[k]);
      f->skipped.push_back({{"frame", frame}, {"error", errors[k]}});
      continue;
    }
    const FrameReport& r = outs[k]->report;
    f->writer->append(outs[k]->clip_frame);
    f->frames.push_back(r.toJson());
    f->sum.segment_s += r.timings.segment_s;
    f->sum.carve_s += r.timings.carve_s;
    f->sum.surface_s += r.timings.surface_s;
    f->sum.colour_s += r.timings.colour_s;
    f->sum.skeleton_s += r.timings.skeleton_s;
    f->sum.encode_s += r.timings.encode_s;
  }
  f->done = end;
}

// The first look at the take: rig, segmentation, plates, volume, the clip.
void startFollow(const TakeReader& take, const ReconstructOptions& opt, const ReconstructConfig& config, Follow* f) {
  f->config = config;
  if (opt.voxel_size) {
    MUGEN_CHECK(*opt.voxel_size > 0, "--voxel-size", "must be positive, is " << *opt.voxel_size);
    f->config.carve.voxel_size = *opt.voxel_size;
  }
  f->rig = alignRig(take);
  useTakeMasks(take, f->rig, &f->config);
  f->plates = readPlates(take, f->rig, f->config);
  MUGEN_CHECK(f->config.carve.capture_volume || f->rig.capture_volume, opt.take_dir,
              "--follow needs a capture volume in the config or the take's rig (deriving one needs the whole take)");
  f->volume = captureVolume(f->rig, f->config);
  f->writer = std::make_unique<ClipWriter>(opt.out_path, fs::path(opt.take_dir).filename().string(), take.info().fps);
}

}  // namespace

json followTake(const ReconstructOptions& opt, const ReconstructConfig& config, const SkeletonHook& skeleton,
                const FollowOptions& follow) {
  MUGEN_CHECK(!opt.out_path.empty(), "--out", "no output clip given");
  MUGEN_CHECK(opt.first_frame == 0 && !opt.end_frame, "--follow", "reconstructs the whole take: no --frames");
  if (follow.nice > 0) ::setpriority(PRIO_PROCESS, 0, follow.nice);
  Stopwatch total;
  GrowingTake growing(opt.take_dir, opt.out_path + ".follow-" + std::to_string(::getpid()));
  json info;
  const double t0 = nowS();
  while (!growing.poll(&info)) {
    MUGEN_CHECK(nowS() - t0 < follow.start_timeout_s, opt.take_dir,
                "no take.json after " << follow.start_timeout_s << " s: is the take being recorded?");
    std::this_thread::sleep_for(std::chrono::duration<double>(follow.poll_s));
  }
  const int threads = opt.threads > 0 ? opt.threads : tbb::this_task_arena::max_concurrency();
  tbb::task_arena arena(threads);
  Follow f;
  double take_end_s = -1, last_log = nowS();
  uint32_t behind_at_end = 0, take_sets = 0;
  int open_failures = 0;
  for (;;) {
    const bool recording = info.at("status").get<std::string>() == "recording";
    const size_t cams = info.at("cameras").size();
    // A finished take's count is take.json's; a growing one's, the whole index entries.
    const uint32_t available = recording ? growing.committed(cams) : info.at("frame_count").get<uint32_t>();
    if (!recording && take_end_s < 0) {
      take_end_s = nowS();
      behind_at_end = available - std::min(available, f.done);
      take_sets = available;
    }
    f.max_behind = std::max(f.max_behind, available - std::min(available, f.done));
    if (available > f.done) {
      // A batch of at most two frames per thread, so the clip grows in steps of a second or so.
      const uint32_t end = std::min(available, f.done + static_cast<uint32_t>(2 * threads));
      std::unique_ptr<TakeReader> take;
      try {
        take = growing.open(info, end);
        open_failures = 0;
      } catch (const Error& e) {
        // An entry seen while its bytes were still arriving: look again shortly. A finished
        // take's view has to open.
        if (!recording || ++open_failures > 20) throw;
        std::this_thread::sleep_for(std::chrono::duration<double>(follow.poll_s));
        MUGEN_CHECK(growing.poll(&info), opt.take_dir, "take.json disappeared while following the take");
        continue;
      }
      if (!f.writer) startFollow(*take, opt, config, &f);
      reconstructBatch(*take, end, skeleton, arena, &f);
    } else if (!recording) {
      break;
    } else {
      std::this_thread::sleep_for(std::chrono::duration<double>(follow.poll_s));
    }
    if (nowS() - last_log >= 5) {
      last_log = nowS();
      spdlog::info("follow: {} frame sets recorded, {} reconstructed ({} behind, {:.1f} s of take)", available, f.done,
                   available - std::min(available, f.done), (available - std::min(available, f.done)) / info.value("fps", 30.0));
    }
    MUGEN_CHECK(growing.poll(&info), opt.take_dir, "take.json disappeared while following the take");
  }
  MUGEN_CHECK(f.writer && f.writer->framesWritten() > 0, opt.take_dir,
              "no frame could be reconstructed (" << f.skipped.size() << " skipped)");
  f.writer->finish();
  const double after_end = nowS() - take_end_s;
  const double fps = info.value("fps", 30.0);
  spdlog::info("follow: clip complete {:.1f} s after the take ended ({} frame sets behind at its end)", after_end,
               behind_at_end);
  const double n = static_cast<double>(f.writer->framesWritten());
  return {{"command", "reconstruct"},
          {"take", opt.take_dir},
          {"out", opt.out_path},
          {"threads", threads},
          {"voxel_size", f.config.carve.voxel_size},
          {"cameras", f.rig.cameras.size()},
          {"frames_written", f.writer->framesWritten()},
          {"frames_skipped", f.skipped.size()},
          {"skipped", f.skipped},
          {"mean_ms_per_frame",
           {{"segment", f.sum.segment_s / n * 1e3},
            {"carve", f.sum.carve_s / n * 1e3},
            {"surface", f.sum.surface_s / n * 1e3},
            {"colour", f.sum.colour_s / n * 1e3},
            {"skeleton", f.sum.skeleton_s / n * 1e3},
            {"encode", f.sum.encode_s / n * 1e3}}},
          {"total_s", total.seconds()},
          {"follow",
           {{"take_status", info.value("status", std::string())},
            {"take_frame_sets", take_sets},
            {"max_behind_frames", f.max_behind},
            {"behind_at_take_end_frames", behind_at_end},
            {"behind_at_take_end_s", behind_at_end / fps},
            {"clip_complete_after_take_end_s", after_end}}},
          {"frames", f.frames}};
}

}  // namespace mugen::reconstruct
