#include "preprocess/link/pacing.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"

namespace mugen::link {

double poseTravel(const Skeleton& source, const Skeleton& target, double yaw,
                  const Eigen::Vector3d& translation, double sample_rate) {
  if (!source.valid || !target.valid || source.parts.empty() || source.parts.size() != target.parts.size())
    return -1;
  SkeletonMatch m;
  m.matched = true;
  m.yaw = yaw;
  m.translation = translation;
  const ResampledPair rp = resamplePair(source, target, m, sample_rate);
  if (rp.parts_source.empty()) return -1;
  double sum = 0;
  size_t n = 0;
  for (size_t k = 0; k < rp.parts_source.size(); ++k)
    for (size_t i = 0; i < rp.parts_source[k].size() && i < rp.parts_target[k].size(); ++i, ++n)
      sum += (rp.parts_source[k][i] - rp.parts_target[k][i]).norm();
  return n ? sum / n : -1;
}

namespace {

std::vector<Eigen::Vector3f> sampledPoints(const Skeleton& s) {
  constexpr size_t kMaxPoints = 256;
  size_t n = 0;
  for (const SkeletonPart& p : s.parts) n += p.points.size();
  const size_t stride = std::max<size_t>(1, (n + kMaxPoints - 1) / kMaxPoints);
  std::vector<Eigen::Vector3f> out;
  size_t i = 0;
  for (const SkeletonPart& p : s.parts)
    for (const Eigen::Vector3f& q : p.points)
      if (i++ % stride == 0) out.push_back(q);
  return out;
}

double oneWay(const std::vector<Eigen::Vector3f>& from, const std::vector<Eigen::Vector3f>& to) {
  double sum = 0;
  for (const auto& p : from) {
    float best = std::numeric_limits<float>::max();
    for (const auto& q : to) best = std::min(best, (p - q).squaredNorm());
    sum += std::sqrt(best);
  }
  return sum / static_cast<double>(from.size());
}

}  // namespace

double clipPointSpeedQuantile(const std::vector<ClipSkeletons>& clips, double quantile, double sample_rate) {
  MUGEN_CHECK(quantile >= 0 && quantile <= 1, "clip point speed", "quantile " << quantile << " outside 0..1");
  std::vector<std::pair<size_t, size_t>> steps;  // (clip, frame): frame -> frame + 1
  for (size_t c = 0; c < clips.size(); ++c)
    for (size_t f = 0; f + 1 < clips[c].frames.size(); ++f) steps.push_back({c, f});
  std::vector<double> speeds(steps.size(), -1);
  tbb::parallel_for(size_t{0}, steps.size(), [&](size_t s) {
    const Skeleton& a = clips[steps[s].first].frames[steps[s].second];
    const Skeleton& b = clips[steps[s].first].frames[steps[s].second + 1];
    if (!a.valid || !b.valid) return;
    const auto pa = sampledPoints(a), pb = sampledPoints(b);
    if (pa.empty() || pb.empty()) return;
    speeds[s] = 0.5 * (oneWay(pa, pb) + oneWay(pb, pa));
  });
  std::vector<double> all;
  for (double v : speeds)
    if (v >= 0) all.push_back(v);
  if (all.empty()) return 0;
  const size_t k = std::min(all.size() - 1, static_cast<size_t>(std::floor(quantile * (all.size() - 1))));
  std::nth_element(all.begin(), all.begin() + k, all.end());
  return all[k];
}

int transitionFrames(double travel, double reference_speed, const PacingOptions& o) {
  MUGEN_CHECK(o.min_frames >= 1 && o.max_frames >= o.min_frames, "link --min-transition-frames/--max-transition-frames",
              "need 1 <= least (" << o.min_frames << ") <= most (" << o.max_frames << ")");
  MUGEN_CHECK(o.pop > 0, "transition pacing", "the designed speed ratio must be positive, not " << o.pop);
  if (!(travel >= 0) || !(reference_speed > 0)) return o.max_frames;
  const double steps = std::ceil(1.5 * travel / (o.pop * reference_speed) - 1e-9);
  return static_cast<int>(std::clamp(steps - 1, static_cast<double>(o.min_frames), static_cast<double>(o.max_frames)));
}

}  // namespace mugen::link
