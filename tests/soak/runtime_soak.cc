// Runtime soak: a performance played as fast as the machine allows for a given number of
// simulated hours, in random or interactive mode (seeded requests), with corrupt clips swapped
// in at random moments. Resident memory and the frame cache are sampled over time; every
// display frame is checked against the content clock. Exits 1 when resident memory grows by
// more than --max-growth-mb per simulated hour after the warm-up, a display frame is missed, or
// a corrupt clip is not taken out. docs/reliability.md, "Soak runs".
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <random>
#include <spdlog/spdlog.h>
#include <string>
#include <vector>

#include "core/clip.h"
#include "core/error.h"
#include "core/fileio.h"
#include "core/gl/context.h"
#include "core/graph.h"
#include "core/report.h"
#include "runtime/playback.h"
#include "tests/support/loop_graph.h"

namespace fs = std::filesystem;
using nlohmann::json;
using namespace mugen;
using namespace mugen::runtime;

namespace {

struct Args {
  double hours = 2;          // simulated hours of content
  double warmup_hours = 1;   // memory growth is judged after this
  std::string mode = "random";
  bool render = false;       // headless EGL rendering (slow on a software rasteriser)
  int clips = 8;
  uint32_t frames = 240;     // per clip
  int corrupt = 2;           // clips corrupted during the run
  double sample_s = 60;      // simulated seconds between samples
  double max_growth_mb = 1;  // per simulated hour, after the warm-up
  uint64_t seed = 1;
  std::string dir;           // work folder (default: a fresh one under /tmp)
  std::string report;
};

// A performer-sized cylinder of rings x segments vertices, swaying with the frame.
Mesh performer(uint32_t f, int clip) {
  constexpr int kRings = 40, kSegments = 48;
  Mesh m;
  const float sway = 0.05f * std::sin(0.2f * static_cast<float>(f) + static_cast<float>(clip));
  for (int r = 0; r < kRings; ++r)
    for (int s = 0; s < kSegments; ++s) {
      const float a = 6.2831853f * static_cast<float>(s) / kSegments;
      const float z = 1.7f * static_cast<float>(r) / (kRings - 1);
      const float rad = 0.15f + 0.05f * std::sin(3.0f * z + static_cast<float>(clip));
      m.positions.push_back({rad * std::cos(a) + sway * z, rad * std::sin(a), z});
      m.colors.push_back(Rgb{static_cast<uint8_t>(60 + 20 * clip), static_cast<uint8_t>(r * 5), 90});
    }
  for (int r = 0; r + 1 < kRings; ++r)
    for (int s = 0; s < kSegments; ++s) {
      const uint32_t a = static_cast<uint32_t>(r * kSegments + s);
      const uint32_t b = static_cast<uint32_t>(r * kSegments + (s + 1) % kSegments);
      m.triangles.push_back({a, b, a + kSegments});
      m.triangles.push_back({b, b + kSegments, a + kSegments});
    }
  m.computeNormals();
  return m;
}

// Clips of `frames` frames linked in a ring, each with a loop and a way to the next and the one
// after (cuts: no transition clip files).
void writeGraph(const std::string& dir, int nclips, uint32_t frames) {
  test::writeLoopGraph(dir, nclips, frames, performer, [&](MotionGraph& g, const Transition& self) {
    for (int step = 1; step <= 2; ++step) {
      Transition t = self;
      t.from_frame = frames * static_cast<uint32_t>(step) / 3;
      t.to_clip = (self.from_clip + step) % nclips;
      t.to_frame = 3;
      g.transitions.push_back(t);
    }
  });
}

// Corruption k, under the running playback: even k overwrites 64 bytes in the middle of the
// file, odd k cuts the file to half its size (both in place: a file replaced by rename would
// not reach readers that hold the old one open).
void corruptClip(const std::string& path, int k) {
  const auto size = static_cast<long>(fs::file_size(path));
  if (k % 2 == 0) {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(size / 2);
    for (int i = 0; i < 64; ++i) f.put(static_cast<char>(0x5A ^ i));
    return;
  }
  fs::resize_file(path, static_cast<uintmax_t>(size / 2));
}

struct Sample {
  double sim_h, wall_s;
  size_t rss, cache_frames, cache_bytes;
  uint64_t hits, misses;
};

// Least-squares slope of resident memory (MB) over simulated hours, from `from_h` on.
double rssSlope(const std::vector<Sample>& s, double from_h, size_t* used) {
  double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (const Sample& x : s) {
    if (x.sim_h < from_h) continue;
    const double y = static_cast<double>(x.rss) / 1e6;
    n += 1, sx += x.sim_h, sy += y, sxx += x.sim_h * x.sim_h, sxy += x.sim_h * y;
  }
  *used = static_cast<size_t>(n);
  const double d = n * sxx - sx * sx;
  return n >= 2 && d > 0 ? (n * sxy - sx * sy) / d : 0;
}

int run(const Args& a) {
  const std::string dir = a.dir.empty() ? "/tmp/mugen-runtime-soak-" + std::to_string(::getpid()) : a.dir;
  fs::create_directories(dir);
  writeGraph(dir, a.clips, a.frames);
  std::unique_ptr<gl::EglOffscreenContext> ctx;
  if (a.render) {
    ctx = std::make_unique<gl::EglOffscreenContext>();
    ctx->makeCurrent();
  }
  PlaybackOptions po;
  po.graph_dir = dir;
  po.render = a.render;
  po.mode = a.mode;
  po.config.seed = a.seed;
  po.event_log_path = dir + "/events.jsonl";
  Playback p(po);
  const double hz = po.config.display_hz;
  const uint64_t content_mhz = 30000, display_mhz = static_cast<uint64_t>(std::llround(hz * 1000));
  const uint64_t total = static_cast<uint64_t>(a.hours * 3600 * hz);
  const uint64_t sample_every = std::max<uint64_t>(1, static_cast<uint64_t>(a.sample_s * hz));

  std::mt19937_64 rng(a.seed);
  // Corruptions at random moments inside the first simulated hour (or the run, if shorter),
  // of clips 1.. (clip 0 stays, so that something always plays).
  const double span = std::min(1.0, a.hours) * 3600 * hz;
  std::vector<std::pair<uint64_t, int>> corruptions;
  for (int k = 0; k < std::min(a.corrupt, a.clips - 1); ++k)
    corruptions.push_back({static_cast<uint64_t>(span * (0.1 + 0.8 * std::uniform_real_distribution<>(0, 1)(rng))), 1 + k});
  std::sort(corruptions.begin(), corruptions.end());
  std::uniform_real_distribution<> gap_s(1.0, 8.0);
  std::uniform_int_distribution<int> pick(0, a.clips - 1);
  uint64_t next_request = static_cast<uint64_t>(gap_s(rng) * hz);
  const bool interactive = a.mode == "interactive";

  std::vector<Sample> samples;
  uint64_t missed = 0, requests = 0;
  json first_miss;
  size_t next_corruption = 0;
  const Stopwatch wall;
  for (uint64_t n = 0; n < total; ++n) {
    if (next_corruption < corruptions.size() && n == corruptions[next_corruption].first) {
      const int c = corruptions[next_corruption].second;
      corruptClip(dir + "/motion" + std::to_string(c) + ".clip", static_cast<int>(next_corruption));
      std::printf("display frame %lu: motion%d corrupted\n", static_cast<unsigned long>(n), c);
      ++next_corruption;
    }
    if (interactive && n == next_request) {
      p.requestMotion("motion" + std::to_string(pick(rng)), "soak");
      ++requests;
      next_request = n + static_cast<uint64_t>(gap_s(rng) * hz);
    }
    const DisplayFrame& d = p.step();
    // The content the clock asks for at display frame n: floor(n * content / display), plus
    // the one step the playback takes when it starts.
    const uint64_t expect = 1 + static_cast<uint64_t>(static_cast<unsigned __int128>(n) * content_mhz / display_mhz);
    const auto shown = p.currentFrame();
    const bool ok = d.index == n && p.player().step() == expect && shown &&
                    (d.shown.clip >= 0 || d.shown.transition >= 0) &&
                    (d.shown.clip < 0 || shown->source_frame == d.shown.frame);
    if (!ok && missed++ == 0)
      first_miss = {{"display_frame", n}, {"index", d.index}, {"content_steps", p.player().step()},
                    {"expected_steps", expect}};
    if (n % sample_every == 0 || n + 1 == total) {
      const json r = p.report();
      samples.push_back({static_cast<double>(n) / hz / 3600, wall.seconds(), residentBytes(),
                         r["cache"]["frames"].get<size_t>(), r["cache"]["bytes"].get<size_t>(),
                         r["cache"]["hits"].get<uint64_t>(), r["cache"]["misses"].get<uint64_t>()});
      if (n % (sample_every * 30) == 0)
        std::printf("%.2f of %.2f simulated hours, %.0f s, resident %.1f MB, cache %zu frames\n",
                    samples.back().sim_h, a.hours, samples.back().wall_s, samples.back().rss / 1e6,
                    samples.back().cache_frames);
    }
  }
  const json rep = p.report();
  size_t used = 0;
  const double slope = rssSlope(samples, a.warmup_hours, &used);
  double lo = 1e300, hi = 0;
  for (const Sample& s : samples)
    if (s.sim_h >= a.warmup_hours) lo = std::min(lo, s.rss / 1e6), hi = std::max(hi, s.rss / 1e6);
  const uint64_t removed = rep["clips_removed"].get<uint64_t>();
  const bool pass = used >= 2 && slope <= a.max_growth_mb && missed == 0 && removed == corruptions.size();
  json out = {{"mode", a.mode},
              {"render", a.render},
              {"simulated_hours", a.hours},
              {"warmup_hours", a.warmup_hours},
              {"display_frames", total},
              {"wall_s", wall.seconds()},
              {"simulated_per_wall", a.hours * 3600 / std::max(1e-9, wall.seconds())},
              {"missed_display_frames", missed},
              {"requests", requests},
              {"corruptions", corruptions.size()},
              {"clips_removed", removed},
              {"rss_slope_mb_per_simulated_hour", slope},
              {"rss_samples_after_warmup", used},
              {"rss_after_warmup_mb", {{"min", used ? lo : 0}, {"max", hi}}},
              {"pass", pass},
              {"playback", rep}};
  if (missed) out["first_miss"] = first_miss;
  for (const Sample& s : samples)
    out["samples"].push_back({{"simulated_h", s.sim_h}, {"wall_s", s.wall_s}, {"rss_bytes", s.rss},
                              {"cache_frames", s.cache_frames}, {"cache_bytes", s.cache_bytes},
                              {"cache_hits", s.hits}, {"cache_misses", s.misses}});
  if (!a.report.empty()) writeJsonAtomic(a.report, out);
  std::printf("%s: %.2f simulated hours in %.0f s (%.0fx), %lu display frames missed, %lu requests, "
              "%lu of %zu corrupt clips taken out, resident memory after hour %.2g: %.3f MB per "
              "simulated hour (%zu samples, %.1f to %.1f MB): %s\n",
              a.mode.c_str(), a.hours, wall.seconds(), a.hours * 3600 / std::max(1e-9, wall.seconds()),
              static_cast<unsigned long>(missed), static_cast<unsigned long>(requests),
              static_cast<unsigned long>(removed), corruptions.size(), a.warmup_hours, slope, used,
              used ? lo : 0, hi, pass ? "pass" : "FAIL");
  if (a.dir.empty()) fs::remove_all(dir);
  return pass ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"mugen runtime soak: play for simulated hours as fast as possible, sample memory"};
  Args a;
  app.add_option("--hours", a.hours, "simulated hours of content")->capture_default_str();
  app.add_option("--warmup-hours", a.warmup_hours, "memory growth is judged after this")->capture_default_str();
  app.add_option("--mode", a.mode, "random or interactive (seeded requests every 1-8 s)")->capture_default_str();
  app.add_flag("--render", a.render, "render every display frame headless (EGL)");
  app.add_option("--clips", a.clips, "clips in the graph")->capture_default_str();
  app.add_option("--frames", a.frames, "frames per clip")->capture_default_str();
  app.add_option("--corrupt", a.corrupt, "clips corrupted during the first simulated hour")->capture_default_str();
  app.add_option("--sample-s", a.sample_s, "simulated seconds between samples")->capture_default_str();
  app.add_option("--max-growth-mb", a.max_growth_mb, "allowed growth per simulated hour")->capture_default_str();
  app.add_option("--seed", a.seed, "seed of the corruptions, requests and director")->capture_default_str();
  app.add_option("--dir", a.dir, "work folder (kept); default a temporary one");
  app.add_option("--report", a.report, "write a JSON summary here");
  CLI11_PARSE(app, argc, argv);
  try {
    if (a.mode != "random" && a.mode != "interactive") throw Error("--mode", "random or interactive, got '" + a.mode + "'");
    if (!(a.hours > 0) || a.clips < 2 || a.frames < 30) throw Error("arguments", "need --hours > 0, --clips >= 2, --frames >= 30");
    if (!(a.hours > a.warmup_hours)) throw Error("--hours", "must exceed --warmup-hours (memory growth is judged after it)");
    spdlog::set_level(spdlog::level::warn);
    return run(a);
  } catch (const Error& e) {
    std::fprintf(stderr, "runtime_soak: error: %s\n", e.what());
    return 2;
  }
}
