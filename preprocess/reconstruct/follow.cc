#include "preprocess/reconstruct/follow.h"

#include <spdlog/spdlog.h>
#include <sys/resource.h>
#include <tbb/parallel_pipeline.h>
#include <time.h>
#include <tbb/task_arena.h>

#include <atomic>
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

// The follower's state across the pipeline's stages.
struct Follow {
  Rig rig;
  std::vector<Image> plates;
  Eigen::AlignedBox3d volume;
  ReconstructConfig config;
  std::unique_ptr<ClipWriter> writer;
  std::atomic<uint32_t> done{0};  // frame sets collected, in take order (the output stage writes it)
  json frames = json::array(), skipped = json::array();
  FrameTimings sum;
};

double cpuS() {
  timespec ts{};
  ::clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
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

// The pipeline's source side: waits for frame sets to be committed and hands out a finished-take
// view that holds them. Also keeps the tally of how far behind the recording the follower is.
class SetSource {
 public:
  SetSource(GrowingTake& growing, json info, const ReconstructOptions& opt, const FollowOptions& follow,
            const Follow& f)
      : growing_(growing), info_(std::move(info)), opt_(opt), follow_(follow), f_(f) {}

  // A view holding frame set `frame`, once it is committed; null when the take ended before it
  // or the follower was told to stop.
  std::shared_ptr<const TakeReader> waitFor(uint32_t frame);

  double fps() const { return info_.value("fps", 30.0); }
  const json& info() const { return info_; }
  double take_end_s = -1;          // steady clock when the follower saw the take end
  uint32_t behind_at_end = 0, take_sets = 0, max_behind = 0, last_available = 0;
  double rate_at_end = 0;          // sets reconstructed per second until the take ended
  double start_s = nowS();
  bool stopped = false;

 private:
  void note(bool recording, uint32_t available);

  GrowingTake& growing_;
  json info_;
  const ReconstructOptions& opt_;
  const FollowOptions& follow_;
  const Follow& f_;
  std::shared_ptr<const TakeReader> view_;
  uint32_t view_sets_ = 0;
  int open_failures_ = 0;
  double last_log_ = nowS(), last_look_ = 0;
};

void SetSource::note(bool recording, uint32_t available) {
  const uint32_t done = f_.done.load();
  const uint32_t behind = available - std::min(available, done);
  last_available = available;
  max_behind = std::max(max_behind, behind);
  const double rate = done / std::max(1e-9, nowS() - start_s);
  if (!recording && take_end_s < 0) {
    take_end_s = nowS();
    behind_at_end = behind;
    take_sets = available;
    rate_at_end = rate;
  }
  if (nowS() - last_log_ >= 5) {
    last_log_ = nowS();
    spdlog::info("follow: {} frame sets recorded, {} reconstructed ({} behind, {:.1f} s of take; {:.2f} sets/s, "
                 "the take delivers {:g})",
                 available, done, behind, behind / fps(), rate, fps());
  }
}

std::shared_ptr<const TakeReader> SetSource::waitFor(uint32_t frame) {
  for (;;) {
    if (follow_.stop && follow_.stop->load()) {
      stopped = true;
      return nullptr;
    }
    // Behind the recording the view still holds the set; the take is looked at anyway every
    // poll, so how far behind it is (and its end) is known when it happens.
    const bool look = nowS() - last_look_ >= follow_.poll_s;
    if (view_ && frame < view_sets_ && !look) return view_;
    if (look && last_look_ > 0)
      MUGEN_CHECK(growing_.poll(&info_), opt_.take_dir, "take.json disappeared while following the take");
    last_look_ = nowS();
    const bool recording = info_.at("status").get<std::string>() == "recording";
    // A finished take's count is take.json's; a growing one's, the whole index entries.
    const uint32_t available =
        recording ? growing_.committed(info_.at("cameras").size()) : info_.at("frame_count").get<uint32_t>();
    note(recording, available);
    if (view_ && frame < view_sets_) return view_;
    if (frame < available) {
      try {
        view_ = growing_.open(info_, available);
        view_sets_ = available;
        open_failures_ = 0;
        continue;
      } catch (const Error&) {
        // An entry seen while its bytes were still arriving: look again shortly. A finished
        // take's view has to open.
        if (!recording || ++open_failures_ > 20) throw;
      }
    } else if (!recording) {
      return nullptr;
    }
    std::this_thread::sleep_for(std::chrono::duration<double>(follow_.poll_s));
    MUGEN_CHECK(growing_.poll(&info_), opt_.take_dir, "take.json disappeared while following the take");
  }
}

struct FollowItem {
  uint32_t frame = 0;
  std::shared_ptr<const TakeReader> take;  // a view that holds the frame set
  std::unique_ptr<FrameOutput> out;
  std::string error;
};

// In take order: a failed frame stops the run ("fail") or is listed ("skip"); a good one is
// appended to the clip.
void collect(FollowItem& item, Follow* f) {
  if (!item.out) {
    if (f->config.on_error == ReconstructConfig::OnError::kFail)
      throw Error("frame " + std::to_string(item.frame), item.error + " (config on_error \"skip\" would skip it)");
    spdlog::warn("skipping frame {}: {}", item.frame, item.error);
    f->skipped.push_back({{"frame", item.frame}, {"error", item.error}});
  } else {
    const FrameReport& r = item.out->report;
    f->writer->append(item.out->clip_frame);
    f->frames.push_back(r.toJson());
    f->sum.segment_s += r.timings.segment_s;
    f->sum.carve_s += r.timings.carve_s;
    f->sum.surface_s += r.timings.surface_s;
    f->sum.colour_s += r.timings.colour_s;
    f->sum.skeleton_s += r.timings.skeleton_s;
    f->sum.encode_s += r.timings.encode_s;
  }
  f->done = item.frame + 1;
}

// Frame sets from `first` on through a TBB pipeline, as a plain reconstruct runs them: the source
// waits for each set to be committed, frames are reconstructed in parallel (no batch waits for
// its slowest frame) and appended in order. Errors are kept and rethrown once the pipeline has
// drained (a throw through it would cancel the parallel loops of the frames in flight).
void runPipeline(SetSource& source, int threads, tbb::task_arena& arena, const SkeletonHook& skeleton, Follow* f) {
  // The two serial stages may run at once: each keeps its own error.
  std::exception_ptr source_failure, collect_failure;
  std::atomic<bool> stop{false};
  uint32_t next = f->done.load();
  arena.execute([&] {
    tbb::parallel_pipeline(
        static_cast<size_t>(std::max(2, threads)),
        tbb::make_filter<void, std::shared_ptr<FollowItem>>(
            tbb::filter_mode::serial_in_order,
            [&](tbb::flow_control& fc) -> std::shared_ptr<FollowItem> {
              std::shared_ptr<const TakeReader> take;
              if (!stop.load()) try {
                  take = source.waitFor(next);
                } catch (...) {
                  source_failure = std::current_exception();
                }
              if (!take) {
                fc.stop();
                return nullptr;
              }
              auto item = std::make_shared<FollowItem>();
              item->frame = next++;
              item->take = std::move(take);
              return item;
            }) &
            tbb::make_filter<std::shared_ptr<FollowItem>, std::shared_ptr<FollowItem>>(
                tbb::filter_mode::parallel,
                [&](std::shared_ptr<FollowItem> item) {
                  try {
                    item->out = std::make_unique<FrameOutput>(
                        reconstructFrame(f->rig, readFrame(*item->take, f->rig, f->config, f->plates, item->frame),
                                         f->config, f->volume, skeleton));
                  } catch (const std::exception& e) {
                    item->error = e.what();
                  }
                  item->take.reset();
                  return item;
                }) &
            tbb::make_filter<std::shared_ptr<FollowItem>, void>(
                tbb::filter_mode::serial_in_order, [&](std::shared_ptr<FollowItem> item) {
                  if (collect_failure) return;
                  try {
                    collect(*item, f);
                  } catch (...) {
                    collect_failure = std::current_exception();
                    stop = true;
                  }
                }));
  });
  if (collect_failure) std::rethrow_exception(collect_failure);
  if (source_failure) std::rethrow_exception(source_failure);
}

// What the follower did, and where it could not keep up, by how much and what would have.
json followReport(const ReconstructOptions& opt, const Follow& f, const SetSource& s, int threads, double total_s,
                  double cpu_s) {
  const uint32_t done = f.done.load();
  const double n = std::max(1.0, static_cast<double>(f.writer ? f.writer->framesWritten() : 0));
  const double fps = s.fps(), now = nowS();
  const bool ended = s.take_end_s >= 0;
  const double core_s_per_set = done ? cpu_s / done : 0;
  json follow = {{"take_status", s.info().value("status", std::string())},
                 {"take_frame_sets", s.take_sets},
                 {"frames_reconstructed", done},
                 {"stopped", s.stopped},
                 {"max_behind_frames", s.max_behind},
                 {"sets_per_s", done / std::max(1e-9, now - s.start_s)},
                 {"core_s_per_set", core_s_per_set},
                 // Keeping up needs the take's rate: its sets a second times a set's processor time.
                 {"cores_to_keep_up", fps * core_s_per_set},
                 {"behind_at_take_end_frames", nullptr},
                 {"behind_at_take_end_s", nullptr},
                 {"projected_complete_after_take_end_s", nullptr},
                 {"clip_complete_after_take_end_s", nullptr}};
  if (ended) {
    follow["behind_at_take_end_frames"] = s.behind_at_end;
    follow["behind_at_take_end_s"] = s.behind_at_end / fps;
    if (s.rate_at_end > 0) follow["projected_complete_after_take_end_s"] = s.behind_at_end / s.rate_at_end;
    if (!s.stopped) follow["clip_complete_after_take_end_s"] = now - s.take_end_s;
  }
  if (s.stopped) {
    follow["behind_when_stopped_frames"] = s.last_available - std::min(s.last_available, done);
  }
  return {{"command", "reconstruct"},
          {"take", opt.take_dir},
          {"out", opt.out_path},
          {"threads", threads},
          {"voxel_size", f.config.carve.voxel_size},
          {"cameras", f.rig.cameras.size()},
          {"frames_written", f.writer && !s.stopped ? f.writer->framesWritten() : 0},
          {"frames_skipped", f.skipped.size()},
          {"skipped", f.skipped},
          {"mean_ms_per_frame",
           {{"segment", f.sum.segment_s / n * 1e3},
            {"carve", f.sum.carve_s / n * 1e3},
            {"surface", f.sum.surface_s / n * 1e3},
            {"colour", f.sum.colour_s / n * 1e3},
            {"skeleton", f.sum.skeleton_s / n * 1e3},
            {"encode", f.sum.encode_s / n * 1e3}}},
          {"total_s", total_s},
          {"follow", follow},
          {"frames", f.frames}};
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
  SetSource source(growing, info, opt, follow, f);
  const double cpu0 = cpuS();
  if (const auto first = source.waitFor(0)) {
    startFollow(*first, opt, config, &f);
    source.start_s = nowS();
    runPipeline(source, threads, arena, skeleton, &f);
  }
  if (!source.stopped)
    MUGEN_CHECK(f.writer && f.writer->framesWritten() > 0, opt.take_dir,
                "no frame could be reconstructed (" << f.skipped.size() << " skipped)");
  if (!source.stopped) f.writer->finish();
  return followReport(opt, f, source, threads, total.seconds(), cpuS() - cpu0);
}

}  // namespace mugen::reconstruct
