#include "capture/studio/commands.h"

#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "capture/studio/actor.h"
#include "capture/studio/builtin_cast.h"
#include "capture/studio/rig_builder.h"
#include "capture/studio/sim_record.h"
#include "core/cli.h"
#include "core/error.h"
#include "core/report.h"

namespace mugen::studio {

namespace {

struct RecordArgs {
  SimRecordOptions sim;
  std::string place;  // "X,Y,YAW"
  bool no_masks = false;
  bool lit_ground_truth = false;
  std::string codec = frameEncodingName(defaultFrameEncoding());
  CLI::App* record = nullptr;  // capture's `record`, for --frames --out --report
  // Only for the standalone command:
  std::string backend = "sim";
  uint32_t frames = 0;
  std::string out, report;
};

RecordArgs& recordArgs() {
  static RecordArgs args;
  return args;
}

ActorPlacement parsePlace(const std::string& text, double height) {
  ActorPlacement p;
  p.height_m = height;
  if (text.empty()) return p;
  std::istringstream in(text);
  char c1 = 0, c2 = 0;
  in >> p.x >> c1 >> p.y >> c2 >> p.yaw_deg;
  MUGEN_CHECK(in && c1 == ',' && c2 == ',' && (in >> std::ws).eof(), "record --place",
              "'" << text << "' is not X,Y,YAW (metres, metres, degrees)");
  MUGEN_CHECK(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.yaw_deg),
              "record --place", "'" << text << "' has a non-finite number");
  return p;
}

int runRecordWith(uint32_t frames, const std::string& out, const std::string& report) {
  RecordArgs& a = recordArgs();
  SimRecordOptions o = a.sim;
  o.frames = frames;
  o.out_dir = out;
  o.masks = !a.no_masks;
  o.lit_ground_truth = a.lit_ground_truth;
  MUGEN_CHECK(parseFrameEncoding(a.codec, &o.encoding), "record --codec",
              "unknown frame codec \"" << a.codec << "\" (raw, zstd, zstd+left, lz4+left, ...; \":LEVEL\" optional)");
  MUGEN_CHECK(std::isfinite(o.placement.height_m) && o.placement.height_m >= 0, "record --height",
              "height " << o.placement.height_m << " must be >= 0 metres (0: as stored)");
  const double height = o.placement.height_m;
  o.placement = parsePlace(a.place, height);
  const SimRecordResult r = recordSimTake(o);
  nlohmann::json j = toJson(r);
  j["take"] = out;
  j["actor"] = o.actor;
  j["motion"] = o.motion;
  j["rig"] = o.rig_path;
  j["image_scale"] = o.image_scale;
  j["fps"] = o.fps;
  j["degrade"] = {{"blur_sigma_px", o.degrade.blur_sigma_px},
                  {"noise_sigma", o.noise_sigma},
                  {"exposure_spread_stops", o.degrade.exposure_spread_stops},
                  {"exposure_drift_stops", o.degrade.exposure_drift_stops},
                  {"exposure_period_s", o.degrade.exposure_period_s},
                  {"lossy_video", o.degrade.lossy_video}};
  writeReport(report, j);
  std::printf("recorded %u frame sets x %zu cameras into %s: %.2f frame sets/s (%.1f s)\n",
              r.frame_sets, r.cameras, out.c_str(), r.frame_sets_per_second, r.seconds);
  return 0;
}

template <typename T>
T optionValue(CLI::App* app, const char* name, T fallback) {
  CLI::Option* opt = app ? app->get_option_no_throw(name) : nullptr;
  if (!opt || opt->count() == 0) return fallback;
  return opt->as<T>();
}

}  // namespace

void addSimRecordOptions(CLI::App& record) {
  RecordArgs& a = recordArgs();
  a.record = &record;
  auto* g = record.add_option_group("virtual studio (--backend sim)");
  g->add_option("--actor", a.sim.actor,
                "builtin, builtin:seed=N[,KEY=VALUE...] (a varied performer, docs/actors.md), "
                "or a glTF 2.0 file (.glb/.gltf)")
      ->capture_default_str();
  g->add_option("--motion", a.sim.motion, "motion name (see `mugen-capture motions`)");
  g->add_option("--fps", a.sim.fps, "frame sets per second")->capture_default_str();
  g->add_option("--start", a.sim.start_s, "motion time of the first frame, seconds")
      ->capture_default_str();
  g->add_option("--height", a.sim.placement.height_m,
                "scale the actor to this standing height, metres (0: as stored)")
      ->capture_default_str();
  g->add_option("--place", a.place, "X,Y,YAW: where the actor stands (metres, degrees about +Z)");
  g->add_option("--rig", a.sim.rig_path, "rig.json to film through")->check(CLI::ExistingFile);
  g->add_option("--image-scale", a.sim.image_scale,
                "scale every camera's image size and intrinsics (0.5: half resolution)")
      ->capture_default_str();
  g->add_option("--noise", a.sim.noise_sigma, "Gaussian sensor noise, sigma in 8-bit levels")
      ->capture_default_str();
  g->add_option("--blur", a.sim.degrade.blur_sigma_px,
                "lens blur: Gaussian sigma in pixels (the noise then comes after it)")
      ->capture_default_str();
  g->add_option("--exposure-spread", a.sim.degrade.exposure_spread_stops,
                "exposure differs between cameras by up to +-this many stops")
      ->capture_default_str();
  g->add_option("--exposure-drift", a.sim.degrade.exposure_drift_stops,
                "exposure swings over time by +-this many stops (sinusoid, a phase per camera)")
      ->capture_default_str();
  g->add_option("--exposure-period", a.sim.degrade.exposure_period_s,
                "period of the exposure swing, seconds")
      ->capture_default_str();
  g->add_flag("--lossy-video", a.sim.degrade.lossy_video,
              "H.264 round trip of every camera's frames (libx264 CRF 23, yuv420p)");
  g->add_option("--samples", a.sim.samples, "antialiasing samples per pixel (1: none)")
      ->capture_default_str()
      ->check(CLI::Range(1, 16));
  g->add_option("--seed", a.sim.seed, "noise and texture seed")->capture_default_str();
  g->add_flag("--no-masks", a.no_masks, "do not write ground_truth/masks/");
  g->add_option("--codec", a.codec, "frame compression in the take (raw: none)")->capture_default_str();
  g->add_flag("--lit-ground-truth", a.lit_ground_truth,
              "also write ground_truth/lit/: the actor in the colours the cameras record");
}

int runSimRecord() {
  RecordArgs& a = recordArgs();
  MUGEN_CHECK(!a.sim.motion.empty(), "record --motion", "the virtual studio needs a motion name");
  const auto frames = optionValue<uint32_t>(a.record, "--frames", 0);
  const auto out = optionValue<std::string>(a.record, "--out", "");
  const auto report = optionValue<std::string>(a.record, "--report", "");
  return runRecordWith(frames, out, report);
}

void addStandaloneRecordCommand(CLI::App& app) {
  RecordArgs& a = recordArgs();
  auto* record = app.add_subcommand("record", "record a take; here through the virtual studio (--backend sim)");
  record->add_option("--backend", a.backend, "sim: the virtual studio")->capture_default_str();
  record->add_option("--frames", a.frames, "frame sets to record")->required();
  record->add_option("--out", a.out, "take folder to create")->required();
  record->add_option("--report", a.report, "write a JSON summary here");
  addSimRecordOptions(*record);
  a.record = nullptr;
  record->callback([] {
    const int rc = runMain("capture", [] {
      RecordArgs& a = recordArgs();
      MUGEN_CHECK(a.backend == "sim", "record --backend",
                  "unknown backend '" << a.backend << "' (this build records: sim)");
      MUGEN_CHECK(!a.sim.motion.empty(), "record --motion", "the virtual studio needs a motion name");
      return runRecordWith(a.frames, a.out, a.report);
    });
    if (rc) throw CLI::RuntimeError(rc);
  });
}

void addStudioCommands(CLI::App& app) {
  addCastCommand(app);
  static std::string motions_actor = "builtin";
  static std::string motions_report;
  auto* motions = app.add_subcommand("motions", "list an actor's motions and their durations");
  motions->add_option("--actor", motions_actor,
                      "builtin, builtin:seed=N[,KEY=VALUE...], or a glTF 2.0 file (.glb/.gltf)")
      ->capture_default_str();
  motions->add_option("--report", motions_report, "write the list here as JSON");
  motions->callback([] {
    const int rc = runMain("capture", [] {
      const auto actor = loadActor(motions_actor, {});
      nlohmann::json list = nlohmann::json::array();
      for (const MotionInfo& m : actor->motions()) {
        std::printf("%-24s %8.3f s\n", m.name.c_str(), m.duration_s);
        list.push_back({{"name", m.name}, {"duration_s", m.duration_s}});
      }
      writeReport(motions_report, {{"actor", motions_actor}, {"motions", list}});
      return 0;
    });
    if (rc) throw CLI::RuntimeError(rc);
  });

  static RingRigSpec spec;
  static std::string rig_out, rig_report;
  static std::vector<double> dist = {spec.distortion.k1, spec.distortion.k2, spec.distortion.p1,
                                     spec.distortion.p2, spec.distortion.k3};
  auto* mk = app.add_subcommand(
      "make-rig", "write a virtual-studio rig: cameras on a ring, in tiers of height, aimed at the "
                  "capture volume (checked to be seen whole by every camera)");
  mk->add_option("--name", spec.name, "rig name")->capture_default_str();
  mk->add_option("--cameras", spec.cameras, "camera count")->capture_default_str()->check(CLI::Range(1, 64));
  mk->add_option("--radius", spec.ring_radii_m,
                 "ring radii, metres: camera i stands at the (i mod count)-th from the centre")
      ->expected(1, 64)->capture_default_str();
  mk->add_option("--camera-height", spec.camera_heights_m,
                 "camera heights, metres: camera i hangs at the (i mod count)-th")
      ->expected(1, 64)->capture_default_str();
  mk->add_option("--aim-height", spec.aim_heights_m,
                 "heights the cameras aim at above the centre, metres, cycled like --camera-height")
      ->expected(1, 64)->capture_default_str();
  auto* first_az = mk->add_option("--first-azimuth", spec.first_azimuth_deg,
                 "azimuth of cam00, degrees from +X; the others evenly spaced after it")
      ->capture_default_str();
  mk->add_option("--azimuths", spec.azimuths_deg,
                 "every camera's azimuth, degrees from +X, one per camera (instead of "
                 "--first-azimuth's even spacing)")
      ->expected(1, 64)
      ->excludes(first_az);
  mk->add_option("--width", spec.width, "image width, pixels")->capture_default_str();
  mk->add_option("--height", spec.height, "image height, pixels (not metres)")->capture_default_str();
  mk->add_option("--hfov", spec.hfov_deg, "horizontal field of view, degrees")->capture_default_str();
  mk->add_option("--distortion", dist, "k1 k2 p1 p2 k3 (OpenCV)")->expected(5)->capture_default_str();
  mk->add_option("--volume-half", spec.volume_half_m, "capture volume half width, metres")->capture_default_str();
  mk->add_option("--volume-top", spec.volume_top_m, "capture volume top, metres")->capture_default_str();
  mk->add_option("--out", rig_out, "rig.json to write")->required();
  mk->add_option("--report", rig_report, "write a JSON summary here");
  mk->callback([] {
    const int rc = runMain("capture", [] {
      spec.distortion = {dist[0], dist[1], dist[2], dist[3], dist[4]};
      const Rig rig = makeRingRig(spec);
      checkRigSeesVolume(rig, *rig.capture_volume, "make-rig " + spec.name);
      rig.save(rig_out);
      writeReport(rig_report, {{"rig", rig_out}, {"cameras", rig.cameras.size()},
                               {"fx", rig.cameras[0].fx}});
      std::printf("wrote %s: %zu cameras, %dx%d, fx %.2f px\n", rig_out.c_str(),
                  rig.cameras.size(), spec.width, spec.height, rig.cameras[0].fx);
      return 0;
    });
    if (rc) throw CLI::RuntimeError(rc);
  });
}

}  // namespace mugen::studio
