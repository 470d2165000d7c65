// Daemon soak: `mugen-capture serve` with N fake GigE cameras, each a process of its own, in a
// private network and mount namespace, recording take after take for a given time while
// cameras are killed and restarted at random moments, the daemon is killed with SIGKILL (each
// time followed by `recover` and a restart), and the takes' filesystem (a tmpfs of a fixed
// size) fills up once at a random moment. Every frame a camera produced while a take ran is
// accounted for: recorded (its bytes checked against the camera's stamp) or lost with a reason
// the daemon reported. docs/reliability.md, "Soak runs".
#include <arv.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/statvfs.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "capture/aravis/test_pattern.h"
#include "capture/daemon/protocol.h"
#include "core/error.h"
#include "core/fileio.h"
#include "core/report.h"
#include "core/take.h"
#include "tests/capture/fake_gige.h"

namespace fs = std::filesystem;
using nlohmann::json;
using namespace mugen;

namespace {

struct Args {
  double seconds = 600;
  int cameras = 8;
  int kills = 10;
  int dropouts = 20;
  int fs_mb = 400;  // size of the takes' tmpfs
  int width = 160, height = 120;
  uint64_t seed = 1;
  std::string capture_bin;
  std::string dir;
  std::string report;
};

void sleepS(double s) { std::this_thread::sleep_for(std::chrono::duration<double>(s)); }

// ---- one fake camera (a child process): its stamp's camera id is CAMERA | LIFE << 8, and its
// ---- frame counter lives in a shared file, so that it survives the camera's SIGKILL.
struct FillState {
  uint32_t id;
  std::atomic<uint64_t>* next;
};

void fillStampedCallback(ArvBuffer* buffer, void* data, guint32, guint32, ArvPixelFormat) {
  auto* st = static_cast<FillState*>(data);
  size_t size = 0;
  auto* p = static_cast<uint8_t*>(const_cast<void*>(arv_buffer_get_data(buffer, &size)));
  const int w = arv_buffer_get_image_width(buffer), h = arv_buffer_get_image_height(buffer);
  const size_t bytes = static_cast<size_t>(w) * h *
                       ARV_PIXEL_FORMAT_BIT_PER_PIXEL(arv_buffer_get_image_pixel_format(buffer)) / 8;
  if (!p || bytes == 0) return;
  capture::aravis::fillStamped(p, bytes, bytes / h, {st->id, st->next->fetch_add(1), 0});
}

int cameraMain(int index, int life, const std::string& counter) {
  const int fd = ::open(counter.c_str(), O_RDWR | O_CREAT | O_TRUNC, 0644);
  if (fd < 0 || ::ftruncate(fd, 8) != 0) return 3;
  void* m = ::mmap(nullptr, 8, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
  if (m == MAP_FAILED) return 3;
  capture::raiseThisThread(30);  // as the in-process fakes do: a real camera has its own CPU
  const std::string serial = "MUGEN" + std::to_string(index);
  ArvGvFakeCamera* cam = arv_gv_fake_camera_new(test::fakeGigeAddress(index).c_str(), serial.c_str());
  if (!cam || !arv_gv_fake_camera_is_running(cam)) return 4;
  ArvFakeCamera* fake = arv_gv_fake_camera_get_fake_camera(cam);
  auto* st = new FillState{static_cast<uint32_t>(index) | static_cast<uint32_t>(life) << 8,
                           static_cast<std::atomic<uint64_t>*>(m)};
  arv_fake_camera_set_fill_pattern(fake, fillStampedCallback, st);
  arv_fake_camera_set_trigger_frequency(fake, 60.0);
  for (;;) ::pause();
}

// ---- the orchestrator
struct Camera {
  pid_t pid = -1;
  int life = -1;
  double born_s = 0;
  std::atomic<uint64_t>* counter = nullptr;
};

// Losses of one take, by reason, and what could not be accounted for.
struct Tally {
  uint64_t recorded = 0, corrupt = 0, inner_missing = 0, inner_reported = 0;
  uint64_t dropout_lost = 0, dropout_reported = 0, kill_lost = 0, full_lost = 0, unaccounted = 0;
  void add(const Tally& t) {
    recorded += t.recorded, corrupt += t.corrupt, inner_missing += t.inner_missing;
    inner_reported += t.inner_reported, dropout_lost += t.dropout_lost;
    dropout_reported += t.dropout_reported, kill_lost += t.kill_lost, full_lost += t.full_lost;
    unaccounted += t.unaccounted;
  }
  json toJson() const {
    return {{"recorded", recorded}, {"corrupt", corrupt}, {"missing_inside_a_run", inner_missing},
            {"missing_inside_a_run_reported", inner_reported},
            {"lost_at_camera_dropouts", dropout_lost}, {"lost_at_camera_dropouts_reported", dropout_reported}, {"lost_to_daemon_kills", kill_lost},
            {"lost_when_the_disk_filled", full_lost}, {"unaccounted", unaccounted}};
  }
};

// What happened to a camera's life during one take.
struct LifeEvents {
  bool born_in_take = false;
  bool died_in_take = false;
  bool reported_lost = false;  // the daemon showed the camera disconnected with an error
  uint64_t produced_at_start = 0;  // counter when the take started (alive then)
  uint64_t produced_at_end = 0;    // counter when it died, or when the take ended by a kill/abort
  std::string ended_by;            // "kill" or "full" when the take ended so while it lived
  int camera = -1;
};

class Soak {
 public:
  explicit Soak(const Args& a) : a_(a), rng_(a.seed), cams_(static_cast<size_t>(a.cameras)) {}
  int run();

 private:
  void spawnCamera(int i);
  void killCamera(int i);
  void spawnDaemon();
  bool waitConnected(double timeout_s);
  json call(const json& req, bool must = true);
  void take(int n);
  void restartDue(bool all);
  void poll(const json& status);
  std::string watchTake(double length_s, uint64_t* sets_before_kill);
  void endLives(const std::string& why);
  void fillDisk();
  bool dropoutUnreported() const;
  Tally account(const std::string& dir, const std::string& ending, uint64_t sets_before_kill, json* out);
  double now() const { return clock_.seconds(); }

  Args a_;
  std::mt19937_64 rng_;
  std::vector<Camera> cams_;
  pid_t daemon_ = -1;
  std::string sock_, takes_, studio_, log_;
  Stopwatch clock_;
  int lives_ = 0;
  std::map<int, LifeEvents> take_lives_;  // lives seen by the take now running
  std::vector<std::pair<double, int>> restarts_;  // (when, camera)
  std::vector<double> kill_at_, dropout_at_;
  double fill_at_ = -1;
  Tally total_;
  json takes_json_ = json::array();
  std::vector<std::string> failures_;
  double max_kill_loss_sets_ = 0;
  uint64_t kills_done_ = 0, dropouts_done_ = 0;
  bool filled_ = false;
};

void Soak::spawnCamera(int i) {
  Camera& c = cams_[static_cast<size_t>(i)];
  c.life = lives_++;
  const std::string counter = a_.dir + "/life" + std::to_string(c.life) + ".count";
  const std::string self = fs::read_symlink("/proc/self/exe").string();
  // A camera whose address is not free yet (its predecessor's sockets) exits: start it again.
  for (int attempt = 0; attempt < 20; ++attempt) {
    c.pid = ::fork();
    if (c.pid == 0) {
      ::execl(self.c_str(), "daemon_soak", "camera", std::to_string(i).c_str(), std::to_string(c.life).c_str(),
              counter.c_str(), nullptr);
      ::_exit(127);
    }
    sleepS(0.5);
    if (::waitpid(c.pid, nullptr, WNOHANG) == 0) break;
    std::printf("camera %d life %d exited at its start (its address not free yet): again\n", i, c.life);
  }
  for (int k = 0; k < 100 && (!fs::exists(counter) || fs::file_size(counter) < 8); ++k) sleepS(0.02);
  const int fd = ::open(counter.c_str(), O_RDWR);
  c.counter = static_cast<std::atomic<uint64_t>*>(::mmap(nullptr, 8, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0));
  ::close(fd);
  c.born_s = now();
  take_lives_[c.life].born_in_take = true;  // cleared when a take starts
  take_lives_[c.life].camera = i;
}

void Soak::killCamera(int i) {
  Camera& c = cams_[static_cast<size_t>(i)];
  ::kill(c.pid, SIGKILL);
  ::waitpid(c.pid, nullptr, 0);
  LifeEvents& e = take_lives_[c.life];
  e.died_in_take = true;
  e.produced_at_end = c.counter->load();
  c.pid = -1;
}

void Soak::spawnDaemon() {
  daemon_ = ::fork();
  if (daemon_ == 0) {
    const int fd = ::open(log_.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    ::execl(a_.capture_bin.c_str(), "mugen-capture", "serve", "--config", studio_.c_str(), nullptr);
    ::_exit(127);
  }
  for (int i = 0; i < 400 && !fs::exists(sock_); ++i) sleepS(0.05);
}

json Soak::call(const json& req, bool must) {
  json r;
  try {
    r = capture::daemon::request(sock_, req, 30);
  } catch (const Error& e) {
    r = {{"ok", false}, {"error", e.what()}};
  }
  if (must && !r.value("ok", false)) throw Error("daemon", req.dump() + " -> " + r.dump());
  return r;
}

bool Soak::waitConnected(double timeout_s) {
  const double until = now() + timeout_s;
  while (now() < until) {
    const json r = call({{"cmd", "cameras"}}, false);
    bool all = r.value("ok", false);
    if (all)
      for (const auto& c : r["cameras"]) all = all && c["connected"].get<bool>();
    if (all) return true;
    sleepS(0.2);
  }
  return false;
}

void Soak::restartDue(bool all) {
  for (size_t k = 0; k < restarts_.size();) {
    if (all || restarts_[k].first <= now()) {
      spawnCamera(restarts_[k].second);
      restarts_.erase(restarts_.begin() + static_cast<long>(k));
    } else {
      ++k;
    }
  }
}

// Notes which dead cameras the daemon reports as lost (disconnected, with an error).
void Soak::poll(const json& st) {
  for (auto& [life, e] : take_lives_) {
    if (!e.died_in_take || e.reported_lost) continue;
    const json& c = st["cameras"][static_cast<size_t>(e.camera)];
    if (!c["connected"].get<bool>() && !c["error"].get<std::string>().empty()) e.reported_lost = true;
  }
}

// The counters of the cameras alive now, as the end of their frames in this take.
void Soak::endLives(const std::string& why) {
  for (const Camera& c : cams_)
    if (c.pid > 0) {
      take_lives_[c.life].produced_at_end = c.counter->load();
      take_lives_[c.life].ended_by = why;
    }
}

// Fills the takes' filesystem to the last byte with a ballast file.
void Soak::fillDisk() {
  std::FILE* f = std::fopen((takes_ + "/ballast").c_str(), "wb");
  std::vector<char> block(1 << 16, 'x');
  while (f && std::fwrite(block.data(), 1, block.size(), f) == block.size() && std::fflush(f) == 0) {
  }
  if (f) std::fclose(f);
  filled_ = true;
}

// A camera lost and not yet reported: a kill of the daemon now would hide the report.
bool Soak::dropoutUnreported() const {
  for (const auto& [life, e] : take_lives_)
    if (e.died_in_take && !e.reported_lost) return true;
  return false;
}

// Runs the take until its length, a kill or the full disk ends it; returns how it ended.
std::string Soak::watchTake(double length_s, uint64_t* sets_before_kill) {
  const double start = now();
  while (now() - start < length_s) {
    sleepS(0.1);
    restartDue(false);
    const json st = call({{"cmd", "status"}})["status"];
    poll(st);
    if (!dropout_at_.empty() && dropout_at_.front() <= now() && now() - start > 1) {
      dropout_at_.erase(dropout_at_.begin());
      std::vector<int> alive;
      for (int i = 0; i < a_.cameras; ++i)
        if (cams_[static_cast<size_t>(i)].pid > 0) alive.push_back(i);
      if (!alive.empty()) {
        const int i = alive[std::uniform_int_distribution<size_t>(0, alive.size() - 1)(rng_)];
        killCamera(i);
        restarts_.push_back({now() + std::uniform_real_distribution<>(1, 4)(rng_), i});
        ++dropouts_done_;
      }
    }
    if (!kill_at_.empty() && kill_at_.front() <= now() && now() - start > 2 && !dropoutUnreported()) {
      kill_at_.erase(kill_at_.begin());
      *sets_before_kill = call({{"cmd", "status"}})["status"]["sets_written"].get<uint64_t>();
      endLives("kill");
      ::kill(daemon_, SIGKILL);
      ::waitpid(daemon_, nullptr, 0);
      ++kills_done_;
      return "kill";
    }
    if (!filled_ && fill_at_ >= 0 && fill_at_ <= now() && now() - start > 2 && !dropoutUnreported()) {
      fillDisk();
      json s2;
      for (int k = 0; k < 300; ++k) {
        s2 = call({{"cmd", "status"}})["status"];
        if (!s2["recording"].get<bool>()) break;
        sleepS(0.05);
      }
      endLives("full");
      poll(s2);
      if (s2["recording"].get<bool>()) failures_.push_back("the take went on recording on a full disk");
      const json stopped = call({{"cmd", "stop"}}, false);
      if (stopped.value("ok", false) && stopped["take"]["status"] != "aborted")
        failures_.push_back("the take on the full disk ended " + stopped["take"]["status"].dump());
      if (s2["error"].get<std::string>().find("No space") == std::string::npos)
        failures_.push_back("status after the disk filled names no full disk: " + s2["error"].dump());
      return "full";
    }
  }
  const json stopped = call({{"cmd", "stop"}});
  return stopped["take"]["status"].get<std::string>();
}

// Every frame of the take's lives: recorded and checked, or lost with a reason (see the top).
Tally Soak::account(const std::string& dir, const std::string& ending, uint64_t sets_before_kill, json* out) {
  Tally t;
  const TakeReader r(dir);
  const TakeInfo& info = r.info();
  const size_t n = r.cameraCount();
  struct Run {
    uint64_t first = 0, last = 0, frames = 0;
  };
  std::map<int, Run> runs;  // by life
  std::vector<int> prev_life(n, -1);
  std::vector<uint64_t> absent_since(n, 0), budget(n, 0), absent_unlisted(n, 0);
  for (size_t c = 0; c < n; ++c) budget[c] = info.cameras[c].dropped + info.dropped_sets;
  const std::set<uint32_t> listed(info.incomplete_sets.begin(), info.incomplete_sets.end());
  for (uint32_t s = 0; s < r.frameCount(); ++s) {
    const auto set = r.readSet(s);
    for (size_t c = 0; c < n; ++c) {
      if (!set[c]) {
        ++absent_since[c];
        if (!listed.count(s)) ++absent_unlisted[c];
        continue;
      }
      capture::aravis::Stamp st;
      const std::string why = capture::aravis::checkStamped(*set[c], &st);
      if (!why.empty() || (st.camera & 0xff) != c) {
        ++t.corrupt;
        if (t.corrupt == 1) failures_.push_back(dir + ": set " + std::to_string(s) + " camera " + std::to_string(c) + ": " + (why.empty() ? "another camera's image" : why));
        continue;
      }
      ++t.recorded;
      const int life = static_cast<int>(st.camera >> 8);
      Run& run = runs[life];
      if (prev_life[c] == life) {
        if (st.frame <= run.last) {
          failures_.push_back(dir + ": camera " + std::to_string(c) + " frame " + std::to_string(st.frame) + " out of order");
        } else {
          const uint64_t gap = st.frame - run.last - 1;
          const uint64_t by_slots = std::min(gap, absent_since[c]);
          const uint64_t by_count = std::min(gap - by_slots, budget[c]);
          budget[c] -= by_count;
          t.inner_missing += gap;
          t.inner_reported += by_slots + by_count;
          t.unaccounted += gap - by_slots - by_count;
        }
      } else if (runs[life].frames == 0) {
        run.first = st.frame;
      }
      run.last = st.frame, ++run.frames, prev_life[c] = life, absent_since[c] = 0;
    }
  }
  for (size_t c = 0; c < n; ++c)
    if (absent_unlisted[c])
      failures_.push_back(dir + ": camera " + std::to_string(c) + ": " + std::to_string(absent_unlisted[c]) + " absent frames in sets not listed as incomplete");
  json lives = json::array();
  for (const auto& [life, e] : take_lives_) {
    const auto it = runs.find(life);
    const bool seen = it != runs.end() && it->second.frames > 0;
    // Frames the life produced in the take that come after its last recorded one, and (born in
    // the take) before its first.
    const uint64_t from = e.born_in_take ? 0 : (seen ? it->second.first : e.produced_at_start);
    const uint64_t upto = e.produced_at_end;  // exclusive; 0 when it lived past a normal stop
    uint64_t head = seen && e.born_in_take ? it->second.first : 0;
    uint64_t tail = 0;
    if (upto > 0) tail = seen ? (upto > it->second.last + 1 ? upto - it->second.last - 1 : 0) : (upto > from ? upto - from : 0);
    if (e.died_in_take) {
      t.dropout_lost += head + tail;
      if (e.reported_lost) t.dropout_reported += head + tail;
      else t.unaccounted += head + tail;
    } else if (e.ended_by == "kill") {
      t.kill_lost += tail;
      max_kill_loss_sets_ = std::max(max_kill_loss_sets_, static_cast<double>(tail));
    } else if (e.ended_by == "full") {
      t.full_lost += tail;
    }
    if (!e.died_in_take && head) {  // a restarted camera's first frames: must have been counted
      const uint64_t by_count = std::min(head, budget[static_cast<size_t>(e.camera)]);
      budget[static_cast<size_t>(e.camera)] -= by_count;
      t.dropout_lost += head, t.dropout_reported += by_count, t.unaccounted += head - by_count;
    }
    lives.push_back({{"life", life}, {"camera", e.camera}, {"recorded", seen ? it->second.frames : 0},
                     {"born_in_take", e.born_in_take}, {"died_in_take", e.died_in_take},
                     {"reported_lost", e.reported_lost}, {"head_lost", head}, {"tail_lost", tail}});
  }
  *out = {{"take", fs::path(dir).filename().string()}, {"ending", ending}, {"status", info.status},
          {"error", info.error}, {"sets", r.frameCount()}, {"incomplete_sets", info.incomplete_sets.size()},
          {"dropped_sets", info.dropped_sets}, {"frames", t.toJson()}, {"lives", lives}};
  if (ending == "kill") {
    (*out)["sets_written_before_kill"] = sets_before_kill;
    if (r.frameCount() + 30 < sets_before_kill)
      failures_.push_back(dir + ": recovered " + std::to_string(r.frameCount()) + " sets of the " +
                          std::to_string(sets_before_kill) + " reported written before the kill (over 1 s lost)");
  }
  return t;
}

void Soak::take(int n) {
  // Cameras due back come back before the next take, and the daemon must see them all.
  for (const auto& [when, i] : restarts_) sleepS(std::max(0.0, when - now()));
  restartDue(true);
  if (!waitConnected(60)) failures_.push_back("take " + std::to_string(n) + ": not every camera connected within 60 s");
  char name[16];
  std::snprintf(name, sizeof name, "t%03d", n);
  take_lives_.clear();
  for (int i = 0; i < a_.cameras; ++i) {
    const Camera& c = cams_[static_cast<size_t>(i)];
    if (c.pid > 0) take_lives_[c.life] = {false, false, false, c.counter->load(), 0, "", i};
  }
  call({{"cmd", "start"}, {"take", name}});
  uint64_t sets_before_kill = 0;
  const std::string ending = watchTake(std::uniform_real_distribution<>(4, 12)(rng_), &sets_before_kill);
  const std::string dir = takes_ + "/" + name;
  if (ending == "kill") {
    const std::string cmd = a_.capture_bin + " recover " + dir + " > " + a_.dir + "/recover.log 2>&1";
    if (std::system(cmd.c_str()) != 0) failures_.push_back(dir + ": recover failed: " + readFileText(a_.dir + "/recover.log"));
    spawnDaemon();
  } else {
    // A camera lost near the end of the take: give the daemon time to say so.
    for (int k = 0; k < 50; ++k) {
      bool pending = false;
      for (const auto& [life, e] : take_lives_) pending = pending || (e.died_in_take && !e.reported_lost);
      if (!pending) break;
      poll(call({{"cmd", "status"}})["status"]);
      sleepS(0.1);
    }
  }
  if (ending == "full") fs::remove(takes_ + "/ballast");
  json tj;
  try {
    if (ending == "full") {
      try {
        const TakeReader probe(dir);
      } catch (const Error& e) {
        // The full disk left the take unfinished on disk: note it, and recover what it holds.
        failures_.push_back(dir + ": after the disk filled the take is not readable as aborted: " + e.what() +
                            " (recovered for the count)");
        const std::string cmd = a_.capture_bin + " recover " + dir + " > " + a_.dir + "/recover.log 2>&1";
        if (std::system(cmd.c_str()) != 0) failures_.push_back(dir + ": recover failed: " + readFileText(a_.dir + "/recover.log"));
      }
    }
    total_.add(account(dir, ending, sets_before_kill, &tj));
  } catch (const Error& e) {
    failures_.push_back(dir + ": unreadable: " + e.what());
    tj = {{"take", name}, {"ending", ending}, {"error", e.what()}};
  }
  takes_json_.push_back(tj);
  const json& f = tj.contains("frames") ? tj["frames"] : json::object();
  std::printf("%6.0f s  %s %-9s %4u sets, %5lu recorded, %lu lost at drop-outs, %lu to a kill, %lu to the full disk, %lu unaccounted\n",
              now(), name, ending.c_str(), tj.value("sets", 0u), f.value("recorded", 0ul),
              f.value("lost_at_camera_dropouts", 0ul), f.value("lost_to_daemon_kills", 0ul),
              f.value("lost_when_the_disk_filled", 0ul), f.value("unaccounted", 0ul));
  std::fflush(stdout);
  fs::remove_all(dir);  // keeps the small filesystem for the takes to come
}

int Soak::run() {
  takes_ = a_.dir + "/takes";
  sock_ = a_.dir + "/capture.sock";
  studio_ = a_.dir + "/studio.json";
  log_ = a_.dir + "/daemon.log";
  writeJsonAtomic(studio_, test::fakeGigeStudio(a_.cameras, a_.width, a_.height, 30, takes_, sock_));
  std::uniform_real_distribution<> u(0, 1);
  for (int k = 0; k < a_.kills; ++k) kill_at_.push_back(a_.seconds * (0.05 + 0.9 * u(rng_)));
  for (int k = 0; k < a_.dropouts; ++k) dropout_at_.push_back(a_.seconds * (0.02 + 0.96 * u(rng_)));
  std::sort(kill_at_.begin(), kill_at_.end());
  std::sort(dropout_at_.begin(), dropout_at_.end());
  fill_at_ = a_.seconds * (0.3 + 0.4 * u(rng_));
  for (int i = 0; i < a_.cameras; ++i) spawnCamera(i);
  spawnDaemon();
  if (!waitConnected(60)) throw Error("daemon", "the cameras did not all connect within 60 s: " + readFileText(log_));
  int n = 0;
  while (now() < a_.seconds) take(n++);
  ::kill(daemon_, SIGTERM);
  int wst = 0;
  ::waitpid(daemon_, &wst, 0);
  if (!WIFEXITED(wst) || WEXITSTATUS(wst) != 0) failures_.push_back("the daemon did not exit cleanly at the end");
  for (int i = 0; i < a_.cameras; ++i)
    if (cams_[static_cast<size_t>(i)].pid > 0) killCamera(i);
  if (!filled_) failures_.push_back("the disk never filled (no take ran at that moment)");
  const bool pass = failures_.empty() && total_.unaccounted == 0 && total_.corrupt == 0;
  json rep = {{"seconds", now()}, {"cameras", a_.cameras}, {"takes", n}, {"daemon_kills", kills_done_},
              {"camera_dropouts", dropouts_done_}, {"disk_filled", filled_}, {"frames", total_.toJson()},
              {"max_frames_lost_to_a_kill_per_camera", max_kill_loss_sets_}, {"failures", failures_},
              {"pass", pass}, {"per_take", takes_json_}};
  if (!a_.report.empty()) writeJsonAtomic(a_.report, rep);
  std::printf("daemon soak: %.0f s, %d takes, %lu kill -9s, %lu camera drop-outs, disk filled: %s\n"
              "frames: %lu recorded and checked, %lu corrupt, %lu missing inside a camera's run (%lu reported), "
              "%lu lost at drop-outs (%lu reported), %lu to kills (at most %.0f per camera, %.2f s), "
              "%lu when the disk filled, %lu unaccounted: %s\n",
              now(), n, static_cast<unsigned long>(kills_done_), static_cast<unsigned long>(dropouts_done_),
              filled_ ? "yes" : "no", total_.recorded, total_.corrupt, total_.inner_missing,
              total_.inner_reported, total_.dropout_lost, total_.dropout_reported, total_.kill_lost,
              max_kill_loss_sets_, max_kill_loss_sets_ / 30, total_.full_lost, total_.unaccounted,
              pass ? "pass" : "FAIL");
  for (const std::string& f : failures_) std::printf("  %s\n", f.c_str());
  return pass ? 0 : 1;
}

// Outside the namespaces: runs itself again inside `unshare -n -m` with loopback carrying the
// cameras' addresses and a tmpfs of --fs-mb on the takes folder.
int enterNamespaces(const Args& a, int argc, char** argv) {
  const std::string dir = a.dir.empty() ? "/tmp/mugen-daemon-soak-" + std::to_string(::getpid()) : a.dir;
  fs::create_directories(dir + "/takes");
  const std::string script = "ip link set lo up && " + test::fakeGigeSetup(a.cameras) + " && mount -t tmpfs -o size=" +
                             std::to_string(a.fs_mb) + "m mugen-soak " + dir + "/takes && MUGEN_IN_NETNS=1 exec \"$0\" \"$@\"";
  std::vector<std::string> args = {"unshare", "-n", "-m", "sh", "-c", script, fs::read_symlink("/proc/self/exe").string()};
  for (int i = 1; i < argc; ++i) args.push_back(argv[i]);
  if (a.dir.empty()) args.insert(args.end(), {"--dir", dir});
  std::vector<char*> cargs;
  for (auto& s : args) cargs.push_back(s.data());
  cargs.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::execvp("unshare", cargs.data());
    ::_exit(127);
  }
  int wst = 0;
  ::waitpid(pid, &wst, 0);
  if (a.dir.empty()) fs::remove_all(dir);
  return WIFEXITED(wst) ? WEXITSTATUS(wst) : 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 5 && std::string(argv[1]) == "camera") return cameraMain(std::atoi(argv[2]), std::atoi(argv[3]), argv[4]);
  CLI::App app{"mugen daemon soak: fake GigE cameras dropping out, kill -9s with recover, a disk filling up"};
  Args a;
  a.capture_bin = std::string(MUGEN_BIN_DIR) + "/capture/mugen-capture";
  app.add_option("--seconds", a.seconds, "how long to run")->capture_default_str();
  app.add_option("--cameras", a.cameras, "fake GigE cameras (processes)")->capture_default_str();
  app.add_option("--kills", a.kills, "kill -9s of the daemon, at random moments in takes")->capture_default_str();
  app.add_option("--dropouts", a.dropouts, "cameras killed and restarted 1-4 s later")->capture_default_str();
  app.add_option("--fs-mb", a.fs_mb, "size of the takes' filesystem (tmpfs)")->capture_default_str();
  app.add_option("--width", a.width, "image width")->capture_default_str();
  app.add_option("--height", a.height, "image height")->capture_default_str();
  app.add_option("--seed", a.seed, "seed of the moments")->capture_default_str();
  app.add_option("--capture", a.capture_bin, "the mugen-capture program")->capture_default_str();
  app.add_option("--dir", a.dir, "work folder (kept); default a temporary one");
  app.add_option("--report", a.report, "write a JSON summary here");
  CLI11_PARSE(app, argc, argv);
  try {
    if (a.cameras < 1 || a.cameras > 200 || !(a.seconds > 0)) throw Error("arguments", "need 1..200 --cameras and --seconds > 0");
    if (!std::getenv("MUGEN_IN_NETNS")) return enterNamespaces(a, argc, argv);
    ::signal(SIGPIPE, SIG_IGN);
    return Soak(a).run();
  } catch (const Error& e) {
    std::fprintf(stderr, "daemon_soak: error: %s\n", e.what());
    return 2;
  }
}
