#include "runtime/touch/touch_script.h"

#include <cmath>

#include "core/error.h"
#include "runtime/input/scripted_path.h"
#include "runtime/touch/body_parts.h"

namespace mugen::runtime::touch {

namespace {

constexpr double kApproachS = 0.8;   // stand-off to the part
constexpr double kHoldS = 0.25;      // resting on it
constexpr double kRetreatS = 0.75;   // back to the stand-off
constexpr double kStandOffM = 0.45;  // how far from the part the tip waits

constexpr double kSearchS = 3.0;     // how long after the asked time a clear pose is looked for

struct Sample {
  double t_s = 0;
  Skeleton skeleton;
  Eigen::Isometry3d world_from_content = Eigen::Isometry3d::Identity();
};

struct Seen {
  std::vector<Sample> samples;  // the displayed frames from `from_s` on
  std::vector<TouchRecord> touches;
};

// Plays `until_s` of the performance with the stylus on `keys`, as the headless runtime does.
Seen play(const PlaybackOptions& po, const input::InteractionConfig& ic, const std::vector<input::PathKey>& keys,
          double from_s, double until_s) {
  PlaybackOptions o = po;
  o.render = false;
  o.event_log_path.clear();
  Playback playback(o);
  std::unique_ptr<input::ReportSource> source;
  if (!keys.empty()) source = std::make_unique<input::ReplaySource>(input::hydraPath(keys, ic.input));
  else source = std::make_unique<input::ReplaySource>(input::Recording{});
  Interaction interaction(ic, std::move(source));
  const double hz = o.config.display_hz;
  const auto frames = static_cast<uint64_t>(std::ceil(until_s * hz));
  Seen s;
  for (uint64_t i = 0; i < frames; ++i) {
    const double t = static_cast<double>(i) / hz;
    interaction.update(playback, t);
    const DisplayFrame& d = playback.step();
    interaction.afterStep(d);
    if (t >= from_s && playback.currentFrame())
      s.samples.push_back({t, playback.currentFrame()->skeleton, d.shown.world_from_content});
  }
  s.touches = interaction.touches();
  return s;
}

// The part named `name` on a displayed frame, or -1. The head must sit over the body: a raised
// hand can be the highest endpoint (and take the name) for a moment.
int findPart(const Skeleton& sk, const std::string& name, const Eigen::Vector3d& facing) {
  const std::vector<std::string> names = bodyPartNames(sk, facing);
  for (size_t i = 0; i < names.size(); ++i) {
    if (names[i] != name || sk.parts[i].points.empty()) continue;
    if (name == "head") {
      const Eigen::Vector3f off = sk.parts[i].points.back() - sk.centroid();
      if (std::hypot(off.x(), off.y()) > 0.15f) return -1;
    }
    return static_cast<int>(i);
  }
  return -1;
}

}  // namespace

TouchScript scriptTouches(const PlaybackOptions& po, const input::InteractionConfig& ic,
                          const std::vector<TouchTarget>& targets) {
  MUGEN_CHECK(!targets.empty(), "touch script", "no touches asked for");
  for (size_t k = 0; k < targets.size(); ++k) {
    MUGEN_CHECK(targets[k].at_s >= kApproachS, "touch " + targets[k].part,
                "at " << targets[k].at_s << " s: a touch needs " << kApproachS << " s to approach");
    if (k > 0)
      MUGEN_CHECK(targets[k].at_s >= targets[k - 1].at_s, "touch " + targets[k].part, "touches must come in time order");
  }
  std::vector<input::PathKey> keys;
  std::vector<double> times;
  for (const TouchTarget& target : targets) {
    // Where the part is when the tip should reach it, given the touches before this one: the
    // first displayed frame from the asked time on that shows it clearly.
    double at = target.at_s;
    if (!times.empty()) at = std::max(at, times.back() + kHoldS + kRetreatS + kApproachS);
    const Seen s = play(po, ic, keys, at, at + kSearchS);
    const Sample* chosen = nullptr;
    int part = -1;
    for (const Sample& sample : s.samples) {
      part = findPart(sample.skeleton, target.part, ic.touch.facing);
      if (part >= 0) {
        chosen = &sample;
        break;
      }
    }
    if (!chosen) {
      std::string seen;
      if (!s.samples.empty())
        for (const std::string& n : bodyPartNames(s.samples.front().skeleton, ic.touch.facing)) seen += " " + n;
      throw Error("touch " + target.part, "no skeleton displayed between " + std::to_string(at) + " and " +
                                              std::to_string(at + kSearchS) + " s shows a part of that name (at " +
                                              std::to_string(at) + " s the parts are:" + seen + ")");
    }
    const Skeleton& sk = chosen->skeleton;
    const Eigen::Isometry3d& wfc = chosen->world_from_content;
    at = chosen->t_s;
    times.push_back(at);
    const Eigen::Vector3d end = wfc * sk.parts[part].points.back().cast<double>();
    const Eigen::Vector3d centre = wfc * sk.centroid().cast<double>();
    const Eigen::Vector3d facing = (wfc.linear() * ic.touch.facing).normalized();
    // Come from in front of the performer and from the part's own side (above, for the head).
    Eigen::Vector3d out = end - centre;
    out.z() = 0;
    if (out.norm() > 1e-6) out.normalize();
    Eigen::Vector3d dir = facing + (target.part == "head" ? Eigen::Vector3d::UnitZ() : out);
    dir.normalize();
    const Eigen::Vector3d stand_off = end + kStandOffM * dir;
    if (keys.empty()) keys.push_back({0.0, stand_off});
    keys.push_back({at - kApproachS, stand_off});
    keys.push_back({at, end});
    keys.push_back({at + kHoldS, end});
    keys.push_back({at + kHoldS + kRetreatS, stand_off});
  }
  const double end_s = times.back() + kHoldS + kRetreatS + 0.5;
  TouchScript out;
  out.recording = input::hydraPath(keys, ic.input);
  out.touches = play(po, ic, keys, end_s, end_s).touches;
  size_t next = 0;
  for (const TouchRecord& r : out.touches)
    if (next < targets.size() && r.part == targets[next].part) ++next;
  MUGEN_CHECK(next == targets.size(), "touch script",
              "replaying the path touched " << out.touches.size() << " times but not '"
                                            << targets[std::min(next, targets.size() - 1)].part
                                            << "' in order (the stand-off passes another part?)");
  return out;
}

}  // namespace mugen::runtime::touch
