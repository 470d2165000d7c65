#include "preprocess/link/match.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <immintrin.h>
#include <limits>
#include <numbers>

#include "core/error.h"

namespace mugen::link {

namespace {

#pragma GCC diagnostic ignored "-Wpsabi"  // the 8-float vectors never cross a non-inlined call

constexpr float kFar = 1e6f;  // padding: never anyone's nearest neighbour
constexpr double kTwoPi = 2 * std::numbers::pi;

double wrapAngle(double a) {
  a = std::fmod(a, kTwoPi);
  if (a <= -std::numbers::pi) a += kTwoPi;
  if (a > std::numbers::pi) a -= kTwoPi;
  return a;
}

// Squared distance from (ax, ay, az) to the nearest of m (a multiple of kLanes) points, eight
// at a time (GCC vector extensions: two SSE registers, or one AVX register in the AVX2 clone).
typedef float v8f __attribute__((vector_size(32)));
static_assert(MatchSkeleton::kLanes == 8);

inline v8f load8(const float* p) {
  v8f v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

inline float nearestSquared(float ax, float ay, float az, const float* X, const float* Y,
                            const float* Z, int m) {
  v8f best = load8(X) - ax;
  best = best * best + (load8(Y) - ay) * (load8(Y) - ay) + (load8(Z) - az) * (load8(Z) - az);
  for (int j = 8; j < m; j += 8) {
    const v8f dx = load8(X + j) - ax, dy = load8(Y + j) - ay, dz = load8(Z + j) - az;
    const v8f d = dx * dx + dy * dy + dz * dz;
    best = d < best ? d : best;
  }
  float b = best[0];
  for (int l = 1; l < 8; ++l) b = best[l] < b ? best[l] : b;
  return b;
}

// Brent's minimisation of f on [a, b] starting from x (whose value fx is known): golden-section
// steps where parabolic interpolation through the three best points is not trustworthy.
// accept(u) is called whenever u becomes the best point so far.
template <class F, class A>
double brentMinimise(const F& f, const A& accept, double a, double b, double x, double fx,
                     double tol, double* fmin) {
  constexpr double kGold = 0.3819660112501051;
  double w = x, v = x, fw = fx, fv = fx;
  double d = 0, e = 0;
  for (int it = 0; it < 60; ++it) {
    const double xm = 0.5 * (a + b);
    const double tol2 = 2 * tol;
    if (std::abs(x - xm) <= tol2 - 0.5 * (b - a)) break;
    bool golden = true;
    if (std::abs(e) > tol) {
      const double r = (x - w) * (fx - fv);
      double q = (x - v) * (fx - fw);
      double p = (x - v) * q - (x - w) * r;
      q = 2 * (q - r);
      if (q > 0) p = -p;
      q = std::abs(q);
      const double e_prev = e;
      e = d;
      if (std::abs(p) < std::abs(0.5 * q * e_prev) && p > q * (a - x) && p < q * (b - x)) {
        d = p / q;
        const double u = x + d;
        if (u - a < tol2 || b - u < tol2) d = xm >= x ? tol : -tol;
        golden = false;
      }
    }
    if (golden) {
      e = x >= xm ? a - x : b - x;
      d = kGold * e;
    }
    const double u = std::abs(d) >= tol ? x + d : x + (d >= 0 ? tol : -tol);
    const double fu = f(u);
    if (fu <= fx) {
      accept(u);
      if (u >= x) a = x; else b = x;
      v = w; fv = fw;
      w = x; fw = fx;
      x = u; fx = fu;
    } else {
      if (u < x) a = u; else b = u;
      if (fu <= fw || w == x) {
        v = w; fv = fw;
        w = u; fw = fu;
      } else if (fu <= fv || v == x || v == w) {
        v = u; fv = fu;
      }
    }
  }
  *fmin = fx;
  return x;
}

SkeletonMatch finish(const MatchSkeleton& source, const MatchSkeleton& target, double yaw,
                     double cost) {
  SkeletonMatch m;
  m.matched = true;
  m.cost = cost;
  m.points = source.size;
  m.yaw = wrapAngle(yaw);
  // The turn carries the target's centroid onto the source's.
  m.translation = source.centroid.cast<double>() -
                  sourceFromTarget(m.yaw, Eigen::Vector3d::Zero()) * target.centroid.cast<double>();
  return m;
}

}  // namespace

int resampledCount(size_t n, double sample_rate) {
  MUGEN_CHECK(sample_rate > 0, "skeleton resampling", "the sample rate must be > 0, not " << sample_rate);
  return static_cast<int>(std::ceil(static_cast<double>(n) / sample_rate)) + 1;
}

std::vector<Eigen::Vector3f> resamplePolyline(const std::vector<Eigen::Vector3f>& points,
                                              int count) {
  MUGEN_CHECK(!points.empty(), "skeleton resampling", "a part has no points");
  MUGEN_CHECK(count >= 2, "skeleton resampling", "a part needs at least 2 samples, not " << count);
  std::vector<double> arc(points.size(), 0.0);
  for (size_t i = 1; i < points.size(); ++i)
    arc[i] = arc[i - 1] + (points[i] - points[i - 1]).cast<double>().norm();
  const double total = arc.back();
  std::vector<Eigen::Vector3f> out(count);
  size_t seg = 0;
  for (int k = 0; k < count; ++k) {
    const double s = total * k / (count - 1);
    while (seg + 2 < points.size() && arc[seg + 1] < s) ++seg;
    if (points.size() == 1 || total <= 0) {
      out[k] = points.front();
      continue;
    }
    const double len = arc[seg + 1] - arc[seg];
    const double t = len > 0 ? std::clamp((s - arc[seg]) / len, 0.0, 1.0) : 0.0;
    out[k] = (points[seg].cast<double>() * (1 - t) + points[seg + 1].cast<double>() * t).cast<float>();
  }
  out.front() = points.front();
  out.back() = points.back();
  return out;
}

MatchSkeleton prepareForMatch(const Skeleton& s, const MatchParams& params) {
  MatchSkeleton m;
  m.part_count = static_cast<int>(s.parts.size());
  m.valid = s.valid && !s.parts.empty();
  for (const SkeletonPart& p : s.parts)
    if (p.points.empty()) m.valid = false;
  if (!m.valid) return m;
  std::vector<Eigen::Vector3f> pts;
  m.part_begin.push_back(0);
  for (const SkeletonPart& p : s.parts) {
    const auto r = resamplePolyline(p.points, resampledCount(p.points.size(), params.sample_rate));
    pts.insert(pts.end(), r.begin(), r.end());
    m.part_begin.push_back(static_cast<int>(pts.size()));
  }
  Eigen::Vector3d g = Eigen::Vector3d::Zero();
  for (const auto& p : pts) g += p.cast<double>();
  g /= static_cast<double>(pts.size());
  m.centroid = g.cast<float>();
  m.size = static_cast<int>(pts.size());
  std::vector<Eigen::Vector3f> d(m.size);
  for (int i = 0; i < m.size; ++i) d[i] = pts[i] - m.centroid;
  m.ox.resize(m.size);
  m.oy.resize(m.size);
  for (int i = 0; i < m.size; ++i) {
    m.ox[i] = d[i].x();
    m.oy[i] = d[i].y();
  }
  // Every fourth point in part order (an even spread over the whole body), by height in runs
  // of four, the runs with the points farthest from the axis first (a short last run last).
  std::vector<int> sub;
  for (int i = 0; i < m.size; i += 4) sub.push_back(i);
  std::stable_sort(sub.begin(), sub.end(), [&](int a, int b) { return d[a].z() < d[b].z(); });
  const auto radius2 = [&](int i) { return d[i].x() * d[i].x() + d[i].y() * d[i].y(); };
  std::vector<std::vector<int>> runs;
  for (size_t k = 0; k < sub.size(); k += 4)
    runs.emplace_back(sub.begin() + k, sub.begin() + std::min(sub.size(), k + 4));
  const auto reach2 = [&](const std::vector<int>& r) {
    float v = 0;
    for (int i : r) v = std::max(v, radius2(i));
    return v;
  };
  std::stable_sort(runs.begin(), runs.end(), [&](const std::vector<int>& a, const std::vector<int>& b) {
    if ((a.size() == 4) != (b.size() == 4)) return a.size() == 4;
    return reach2(a) > reach2(b);
  });
  for (const auto& r : runs)
    for (int i : r) {
      m.cx.push_back(d[i].x());
      m.cy.push_back(d[i].y());
      m.cz.push_back(d[i].z());
      m.cr.push_back(std::hypot(d[i].x(), d[i].y()));
    }
  // All points by height.
  std::vector<int> by_z(m.size);
  for (int i = 0; i < m.size; ++i) by_z[i] = i;
  std::stable_sort(by_z.begin(), by_z.end(), [&](int a, int b) { return d[a].z() < d[b].z(); });
  constexpr int kL = MatchSkeleton::kLanes;
  const int padded = (m.size + kL - 1) / kL * kL;
  m.x.assign(padded, kFar);
  m.y.assign(padded, kFar);
  m.z.assign(padded, kFar);
  m.radius.assign(m.size, 0.f);
  for (int i = 0; i < m.size; ++i) {
    m.x[i] = d[by_z[i]].x();
    m.y[i] = d[by_z[i]].y();
    m.z[i] = d[by_z[i]].z();
    m.radius[i] = std::hypot(m.x[i], m.y[i]);
  }
  m.coarse_near.assign(m.size, 0);
  m.coarse_gap.assign(m.size, 0.f);
  for (int i = 0; i < m.size; ++i) {
    float best = 3.4e38f;
    for (size_t q = 0; q < m.cx.size(); ++q) {
      const float g = std::sqrt((m.x[i] - m.cx[q]) * (m.x[i] - m.cx[q]) + (m.y[i] - m.cy[q]) * (m.y[i] - m.cy[q]) +
                                (m.z[i] - m.cz[q]) * (m.z[i] - m.cz[q]));
      if (g < best) {
        best = g;
        m.coarse_near[i] = static_cast<int>(q);
      }
    }
    m.coarse_gap[i] = best;
  }
  for (int b = 0; b < padded / kL; ++b) {
    m.block_lo.push_back(m.z[b * kL]);
    m.block_hi.push_back(m.z[std::min(m.size, (b + 1) * kL) - 1]);
  }
  return m;
}

namespace {

// Squared distances from four source points (already turned back by the yaw) to their nearest
// of the target's m points (a multiple of kLanes): four independent minimum chains over the
// same target loads, so the loop is bound by arithmetic, not by the latency of one chain. Each
// distance is the same float expression as nearestSquared's, so the result is identical.
typedef float v4f __attribute__((vector_size(16)));
typedef int v8i __attribute__((vector_size(32)));

inline v8f min8(v8f a, v8f b) { return a < b ? a : b; }

inline v4f nearestSquared4(const float* ax, const float* ay, const float* az, const float* X,
                           const float* Y, const float* Z, int m) {
  v8f best[4];
  for (int k = 0; k < 4; ++k) best[k] = v8f{} + 3.4e38f;
  for (int j = 0; j < m; j += 8) {
    const v8f x = load8(X + j), y = load8(Y + j), z = load8(Z + j);
    for (int k = 0; k < 4; ++k) {
      const v8f dx = x - ax[k], dy = y - ay[k], dz = z - az[k];
      const v8f d = dx * dx + dy * dy + dz * dz;
      best[k] = d < best[k] ? d : best[k];
    }
  }
  // The four horizontal minima at once (a minimum is exact in any order): pairs of lanes, then
  // pairs of pairs within each 128-bit half, then the two halves.
  const v8f t0 = min8(__builtin_shuffle(best[0], best[1], v8i{0, 8, 1, 9, 4, 12, 5, 13}),
                      __builtin_shuffle(best[0], best[1], v8i{2, 10, 3, 11, 6, 14, 7, 15}));
  const v8f t1 = min8(__builtin_shuffle(best[2], best[3], v8i{0, 8, 1, 9, 4, 12, 5, 13}),
                      __builtin_shuffle(best[2], best[3], v8i{2, 10, 3, 11, 6, 14, 7, 15}));
  // t0 lanes: a, b, a, b | a, b, a, b (a = best[0], b = best[1]); t1 the same for c, d.
  const v8f u = min8(__builtin_shuffle(t0, t1, v8i{0, 1, 8, 9, 4, 5, 12, 13}),
                     __builtin_shuffle(t0, t1, v8i{2, 3, 10, 11, 6, 7, 14, 15}));
  // u lanes: a, b, c, d | a, b, c, d.
  const v4f lo = {u[0], u[1], u[2], u[3]}, hi = {u[4], u[5], u[6], u[7]};
  return lo < hi ? lo : hi;
}

// The sum over n source points (coordinates px, py, pz, sorted by height in runs of four) of
// the distance to the nearest target point once the source is turned back by the yaw (c, s):
// |a - R b| = |R^T a - b|, and turning the source back is cheaper than turning the target.
// Summed in point order, so the value is the same however the points are grouped. With a bail,
// stops once the sum exceeds it (checked every four points: a stopped sum is above the bail
// either way, which is all its callers use). Each point's distance goes to dist[i] when dist is
// given.
//
// reach (optional) holds, per point, an upper bound of its nearest distance at this yaw (+inf:
// none). A turn about +Z keeps heights, so the nearest target point lies within reach[i] of the
// point's height; the target being sorted by height, only the run of its blocks that overlaps
// the height band of each four source points is scanned. The minimum over that run is the
// minimum over all points (the nearest is in it, and every point outside is farther than the
// bound even in float arithmetic: |dz| alone exceeds it, and a float sum of squares is never
// below one of its terms), so every distance and every sum is the same as without reach.
// Built for AVX2 and for plain x86-64, picked when the program loads.
__attribute__((target_clones("avx2", "default"))) double nearestSum(
    const float* px, const float* py, const float* pz, int n, const MatchSkeleton& target,
    float c, float s, double bail, const float* reach = nullptr, float* dist = nullptr) {
  constexpr int kL = MatchSkeleton::kLanes;
  const int blocks = static_cast<int>(target.block_lo.size());
  const float* X = target.x.data();
  const float* Y = target.y.data();
  const float* Z = target.z.data();
  const float* lo_z = target.block_lo.data();
  const float* hi_z = target.block_hi.data();
  // Blocks [b0, b1) overlap the heights [lo, hi] (at least one block).
  const auto run = [&](float lo, float hi, int* b0, int* b1) {
    if (!reach) {
      *b0 = 0;
      *b1 = blocks;
      return;
    }
    int a = 0;
    while (a < blocks - 1 && hi_z[a] < lo) ++a;
    int b = a + 1;
    while (b < blocks && lo_z[b] <= hi) ++b;
    *b0 = a;
    *b1 = b;
  };
  double sum = 0;
  int i = 0;
  for (; i + 4 <= n; i += 4) {
    float ax[4], ay[4];
    float lo = 3.4e38f, hi = -3.4e38f;
    for (int k = 0; k < 4; ++k) {
      ax[k] = c * px[i + k] + s * py[i + k];
      ay[k] = -s * px[i + k] + c * py[i + k];
      if (reach) {
        lo = std::min(lo, pz[i + k] - reach[i + k]);
        hi = std::max(hi, pz[i + k] + reach[i + k]);
      }
    }
    int b0, b1;
    run(lo, hi, &b0, &b1);
    // sqrtps rounds correctly, as std::sqrt does.
    const v4f r = _mm_sqrt_ps(nearestSquared4(ax, ay, pz + i, X + b0 * kL, Y + b0 * kL, Z + b0 * kL,
                                              (b1 - b0) * kL));
    for (int k = 0; k < 4; ++k) {
      if (dist) dist[i + k] = r[k];
      sum += r[k];
    }
    if (sum > bail) return sum;
  }
  for (; i < n; ++i) {
    const float ax = c * px[i] + s * py[i];
    const float ay = -s * px[i] + c * py[i];
    int b0, b1;
    run(reach ? pz[i] - reach[i] : 0.f, reach ? pz[i] + reach[i] : 0.f, &b0, &b1);
    const float r = std::sqrt(nearestSquared(ax, ay, pz[i], X + b0 * kL, Y + b0 * kL, Z + b0 * kL, (b1 - b0) * kL));
    if (dist) dist[i] = r;
    sum += r;
    if (sum > bail) return sum;
  }
  return sum;
}

// The one-point-at-a-time scan the fast paths are checked against (costAtYawReference).
double costStridedReference(const MatchSkeleton& source, const MatchSkeleton& target, double yaw) {
  const float c = static_cast<float>(std::cos(yaw)), s = static_cast<float>(std::sin(yaw));
  const int m = static_cast<int>(target.x.size());
  double sum = 0;
  for (int i = 0; i < source.size; ++i) {
    const float ax = c * source.x[i] + s * source.y[i];
    const float ay = -s * source.x[i] + c * source.y[i];
    sum += std::sqrt(nearestSquared(ax, ay, source.z[i], target.x.data(), target.y.data(),
                                    target.z.data(), m));
  }
  return sum;
}

}  // namespace

double predictedYaw(const MatchSkeleton& source, const MatchSkeleton& target) {
  if (!matchable(source, target) || source.part_begin != target.part_begin)
    return std::numeric_limits<double>::quiet_NaN();
  double sn = 0, cs = 0;
  for (int i = 0; i < source.size; ++i) {
    sn += target.ox[i] * source.oy[i] - target.oy[i] * source.ox[i];
    cs += target.ox[i] * source.ox[i] + target.oy[i] * source.oy[i];
  }
  return std::atan2(sn, cs);
}

double costAtYaw(const MatchSkeleton& source, const MatchSkeleton& target, double yaw,
                 double bail) {
  return nearestSum(source.x.data(), source.y.data(), source.z.data(), source.size, target,
                    static_cast<float>(std::cos(yaw)), static_cast<float>(std::sin(yaw)), bail);
}

double costAtYawReference(const MatchSkeleton& source, const MatchSkeleton& target, double yaw) {
  return costStridedReference(source, target, yaw);
}

namespace {

// Per-thread working memory of matchSkeletons (it runs millions of times per search), and the
// coarse samples' cosines and sines (the same values std::cos and std::sin give each time).
struct Scratch {
  int K = -1;
  std::vector<float> cos_k, sin_k;
  std::vector<double> f;
  std::vector<float> coarse_d, coarse_reach;
  std::vector<uint8_t> taken;
  std::vector<int> candidates;
  std::vector<float> ref, last, cur, reach;

  void prepare(int k_count, int nc, int n, double step) {
    if (k_count != K) {
      K = k_count;
      cos_k.resize(K);
      sin_k.resize(K);
      for (int k = 0; k < K; ++k) {
        cos_k[k] = static_cast<float>(std::cos(k * step));
        sin_k[k] = static_cast<float>(std::sin(k * step));
      }
    }
    coarse_d.assign(static_cast<size_t>(K) * nc, std::numeric_limits<float>::infinity());
    coarse_reach.resize(nc);
    taken.assign(K, 0);
    for (auto* v : {&ref, &last, &cur, &reach})
      if (static_cast<int>(v->size()) < n) v->resize(n);
  }
};
thread_local Scratch tScratch;

}  // namespace

SkeletonMatch matchSkeletons(const MatchSkeleton& source, const MatchSkeleton& target,
                             const MatchParams& params) {
  if (!matchable(source, target)) return {};
  const int K = std::max(4, params.coarse_steps);
  const double step = kTwoPi / K;
  // Basins within this factor of the best coarse value are refined too: the best coarse sample
  // need not lie in the basin of the global minimum.
  constexpr double kSecondBasin = 1.05;
  std::vector<double>& f = tScratch.f;
  f.assign(K, 0.0);
  double best = std::numeric_limits<double>::infinity();
  // The coarse pass only picks basins, so the quarter of the points that tell yaws apart is
  // enough for it. A sample that exceeds the running best by the basin margin stops early; its
  // partial sum is then above the final best's margin too, so neither whether it is a candidate
  // nor whether it is below a neighbour depends on the order of the samples. The order can
  // therefore start at the yaw that index correspondence predicts (when the part structures
  // agree), which makes the running best good at once and the others stop after a few points.
  const double predicted = predictedYaw(source, target);
  const int k0 = std::isfinite(predicted)
                     ? static_cast<int>(std::lround(wrapAngle(predicted) / step) % K + K) % K
                     : 0;
  // Each sample after the first scans only the target points within reach (see nearestSum): a
  // point's nearest distance is at most its distance at a neighbouring sample already taken plus
  // how far the turn between them moves it (radius * step); points that sample did not reach
  // before it stopped are scanned in full. The sums are the same as with full scans.
  constexpr float kInf = std::numeric_limits<float>::infinity();
  const int nc = static_cast<int>(source.cx.size());
  Scratch& scratch = tScratch;
  scratch.prepare(K, nc, source.size, step);
  std::vector<float>& coarse_d = scratch.coarse_d;
  std::vector<float>& coarse_reach = scratch.coarse_reach;
  std::vector<uint8_t>& taken = scratch.taken;
  for (int o = 0; o < K; ++o) {
    const int k = (k0 + ((o & 1) ? (o + 1) / 2 : K - o / 2)) % K;
    const int nb[2] = {(k + K - 1) % K, (k + 1) % K};
    bool any = false;
    for (int q = 0; q < nc; ++q) coarse_reach[q] = kInf;
    for (int side = 0; side < 2; ++side) {
      if (!taken[nb[side]]) continue;
      any = true;
      const float* dn = coarse_d.data() + static_cast<size_t>(nb[side]) * nc;
      const float turn = static_cast<float>(step);
      for (int q = 0; q < nc; ++q)
        coarse_reach[q] = std::min(coarse_reach[q], dn[q] * 1.0001f + source.cr[q] * turn + 1e-4f);
    }
    f[k] = nearestSum(source.cx.data(), source.cy.data(), source.cz.data(), nc, target,
                      scratch.cos_k[k], scratch.sin_k[k],
                      best * kSecondBasin, any ? coarse_reach.data() : nullptr,
                      coarse_d.data() + static_cast<size_t>(k) * nc);
    taken[k] = 1;
    best = std::min(best, f[k]);
  }
  std::vector<int>& candidates = scratch.candidates;
  candidates.clear();
  for (int k = 0; k < K; ++k) {
    const double prev = f[(k + K - 1) % K], next = f[(k + 1) % K];
    if (f[k] <= best * kSecondBasin && f[k] <= prev && f[k] <= next) candidates.push_back(k);
  }
  std::stable_sort(candidates.begin(), candidates.end(), [&](int a, int b) { return f[a] < f[b]; });
  if (candidates.size() > 2) candidates.resize(2);
  double best_yaw = 0, best_cost = std::numeric_limits<double>::infinity();
  // The refinement's evaluations are exact full sums, but each scans only the target points
  // within reach (nearestSum): a source point's nearest distance at yaw u is at most its
  // distance d at the best yaw x so far plus how far a turn by |u - x| moves it
  // (radius * |u - x|). At the start, x is the coarse sample, where only the coarse points'
  // distances are known; a point's nearest distance there is at most its nearest coarse point's
  // plus the distance between the two. The factor and the added 0.1 mm cover float rounding.
  // The latest other evaluation bounds the distances too (the smaller bound is used).
  const int n = source.size;
  float* ref_d = scratch.ref.data();
  float* last_d = scratch.last.data();
  float* cur_d = scratch.cur.data();
  float* reach = scratch.reach.data();
  double ref_yaw = 0, last_yaw = 0, cur_yaw = 0;
  bool last_valid = false, pending = false;
  const auto F = [&](double yaw) {
    if (pending) {  // the previous evaluation did not become the best: it is the latest other
      std::swap(last_d, cur_d);
      last_yaw = cur_yaw;
      last_valid = true;
    }
    const float turn = static_cast<float>(std::abs(yaw - ref_yaw));
    for (int i = 0; i < n; ++i) reach[i] = ref_d[i] * 1.0001f + source.radius[i] * turn + 1e-4f;
    if (last_valid) {
      const float turn_last = static_cast<float>(std::abs(yaw - last_yaw));
      for (int i = 0; i < n; ++i)
        reach[i] = std::min(reach[i], last_d[i] * 1.0001f + source.radius[i] * turn_last + 1e-4f);
    }
    cur_yaw = yaw;
    pending = true;
    return nearestSum(source.x.data(), source.y.data(), source.z.data(), n, target,
                      static_cast<float>(std::cos(yaw)), static_cast<float>(std::sin(yaw)), 1e30,
                      reach, cur_d);
  };
  const auto accept = [&](double yaw) {
    std::swap(last_d, ref_d);  // the best so far becomes the latest other
    last_yaw = ref_yaw;
    last_valid = true;
    std::swap(ref_d, cur_d);
    ref_yaw = yaw;
    pending = false;
  };
  for (int k : candidates) {
    double fmin = 0;
    ref_yaw = k * step;
    last_valid = pending = false;
    const float* dk = coarse_d.data() + static_cast<size_t>(k) * nc;
    for (int i = 0; i < n; ++i)
      reach[i] = (dk[source.coarse_near[i]] + source.coarse_gap[i]) * 1.0001f + 1e-4f;
    const double f0 = nearestSum(source.x.data(), source.y.data(), source.z.data(), n, target,
                                 scratch.cos_k[k], scratch.sin_k[k], 1e30, reach, ref_d);
    const double yaw = brentMinimise(F, accept, (k - 1) * step, (k + 1) * step, k * step, f0,
                                     params.yaw_tolerance, &fmin);
    if (fmin < best_cost) {
      best_cost = fmin;
      best_yaw = yaw;
    }
  }
  return finish(source, target, best_yaw, best_cost);
}

SkeletonMatch matchSkeletons(const Skeleton& source, const Skeleton& target,
                             const MatchParams& params) {
  return matchSkeletons(prepareForMatch(source, params), prepareForMatch(target, params), params);
}

SkeletonMatch matchSkeletonsBruteForce(const MatchSkeleton& source, const MatchSkeleton& target,
                                       double step) {
  if (!matchable(source, target)) return {};
  const int K = static_cast<int>(std::lround(kTwoPi / step));
  double best = std::numeric_limits<double>::infinity(), best_yaw = 0;
  for (int k = 0; k < K; ++k) {
    const double c = costAtYaw(source, target, k * kTwoPi / K);
    if (c < best) {
      best = c;
      best_yaw = k * kTwoPi / K;
    }
  }
  return finish(source, target, best_yaw, best);
}

HalfTurnBasins matchHalfTurnBasins(const MatchSkeleton& source, const MatchSkeleton& target,
                                   double yaw, const MatchParams& params) {
  HalfTurnBasins out;
  if (!matchable(source, target)) return out;
  const int K = std::max(4, params.coarse_steps);
  const double step = kTwoPi / K;
  const int half = K / 4;  // samples each side of the basin's centre: a quarter turn
  for (int b = 0; b < 2; ++b) {
    const double centre = yaw + b * std::numbers::pi;
    double best = std::numeric_limits<double>::infinity(), best_yaw = centre;
    for (int k = -half; k <= half; ++k) {
      const double u = centre + k * step;
      const double c = costAtYaw(source, target, u);
      if (c < best) {
        best = c;
        best_yaw = u;
      }
    }
    const auto F = [&](double u) { return costAtYaw(source, target, u); };
    double fmin = best;
    const double refined = brentMinimise(F, [](double) {}, best_yaw - step, best_yaw + step, best_yaw, best,
                                         params.yaw_tolerance, &fmin);
    (b == 0 ? out.near : out.opposite) = finish(source, target, refined, fmin);
  }
  return out;
}

// ---- CylinderBound ----------------------------------------------------------------------------

void CylinderBound::build(const MatchSkeleton& target) {
  constexpr Units kCapUnits = static_cast<Units>(kCap / kUnit);
  static_assert(kCap / kUnit <= std::numeric_limits<Units>::max());
  constexpr size_t kCells = static_cast<size_t>(kRadiusCells) * kHeightCells;
  // The smallest squared distance per cell first (a plain minimum that vectorises), then one
  // root per cell: the units are a non-decreasing function of the squared distance, so the
  // minimum of the units is the units of the minimum.
  constexpr float kUntouched = std::numeric_limits<float>::infinity();
  squared_.assign(kCells, kUntouched);
  const int reach = static_cast<int>(std::ceil(kCap / kCell));
  for (int j = 0; j < target.size; ++j) {
    const float r = std::hypot(target.x[j], target.y[j]);
    const float h = target.z[j];
    const int ir = static_cast<int>(std::floor(r / kCell));
    const int ih = static_cast<int>(std::floor(h / kCell)) + kHeightCells / 2;
    const int pr0 = std::max(0, ir - reach), pr1 = std::min(kRadiusCells - 1, ir + reach);
    for (int ph = std::max(0, ih - reach); ph <= std::min(kHeightCells - 1, ih + reach); ++ph) {
      const float dh = (ph - kHeightCells / 2 + 0.5f) * kCell - h;
      const float dh2 = dh * dh;
      float* row = squared_.data() + static_cast<size_t>(ph) * kRadiusCells;
      for (int pr = pr0; pr <= pr1; ++pr) {
        const float dr = (pr + 0.5f) * kCell - r;
        const float d2 = dr * dr + dh2;
        row[pr] = d2 < row[pr] ? d2 : row[pr];
      }
    }
  }
  table_.resize(kCells);
  for (size_t c = 0; c < kCells; ++c) {
    const float d2 = squared_[c];
    if (d2 == kUntouched) {
      table_[c] = kCapUnits;
      continue;
    }
    // Rounded down, and a little below that, so that float rounding never lifts it.
    const float units = std::sqrt(d2) / kUnit - 1e-2f;
    table_[c] = units <= 0 ? 0 : static_cast<Units>(std::min<float>(units, kCapUnits));
  }
}

CylinderBound::Source CylinderBound::locate(const MatchSkeleton& source) {
  Source s;
  s.cell.resize(source.size);
  s.offset.resize(source.size);
  for (int i = 0; i < source.size; ++i) {
    const float r = std::hypot(source.x[i], source.y[i]);
    const float h = source.z[i];
    const int ir = std::clamp(static_cast<int>(std::floor(r / kCell)), 0, kRadiusCells - 1);
    const int ih = std::clamp(static_cast<int>(std::floor(h / kCell)) + kHeightCells / 2, 0,
                              kHeightCells - 1);
    const float dr = r - (ir + 0.5f) * kCell;
    const float dh = h - (ih - kHeightCells / 2 + 0.5f) * kCell;
    s.cell[i] = static_cast<Cell>(ih * kRadiusCells + ir);
    // Rounded up, with a little slack for float rounding (a point clamped to the table's edge
    // can be far from its cell; its offset then saturates and it adds nothing to the bound).
    const float units = std::ceil(std::sqrt(dr * dr + dh * dh) / kUnit + 1e-2f);
    s.offset[i] = static_cast<Units>(std::min<float>(units, std::numeric_limits<Units>::max()));
  }
  return s;
}

double CylinderBound::bound(const Source& source) const {
  // Integer sums: exact, so the bound is the same whatever the order or vector width.
  int sum = 0;
  const size_t n = source.cell.size();
  const Cell* cell = source.cell.data();
  const Units* off = source.offset.data();
  const Units* table = table_.data();
  for (size_t i = 0; i < n; ++i) {
    const int v = static_cast<int>(table[cell[i]]) - static_cast<int>(off[i]);
    sum += v > 0 ? v : 0;
  }
  return sum * static_cast<double>(kUnit);
}

// ---- part correspondence -----------------------------------------------------------------------

std::vector<int> correspondParts(const Skeleton& source, const Skeleton& target,
                                 const SkeletonMatch& m) {
  const int P = static_cast<int>(source.parts.size());
  if (!m.matched || P == 0 || P != static_cast<int>(target.parts.size())) return {};
  constexpr int kSamples = 16;
  const Eigen::Isometry3d source_from_target = m.sourceFromTarget();
  std::vector<std::vector<Eigen::Vector3d>> src(P), tgt(P);
  for (int k = 0; k < P; ++k) {
    for (const auto& p : resamplePolyline(source.parts[k].points, kSamples)) src[k].push_back(p.cast<double>());
    for (const auto& p : resamplePolyline(target.parts[k].points, kSamples))
      tgt[k].push_back(source_from_target * p.cast<double>());
  }
  std::vector<double> cost(P * P);
  for (int a = 0; a < P; ++a)
    for (int b = 0; b < P; ++b) {
      double d = 0;
      for (int i = 0; i < kSamples; ++i) d += (src[a][i] - tgt[b][i]).norm();
      cost[a * P + b] = d / kSamples;
    }
  std::vector<int> corr(P, -1);
  if (P <= 16) {
    // Exact assignment by dynamic programming over the set of target parts already used.
    const int S = 1 << P;
    std::vector<double> best(S, std::numeric_limits<double>::infinity());
    std::vector<int8_t> choice(S, -1);
    best[0] = 0;
    for (int used = 0; used < S; ++used) {
      if (!std::isfinite(best[used])) continue;
      const int a = __builtin_popcount(used);
      if (a >= P) continue;
      for (int b = 0; b < P; ++b) {
        if (used & (1 << b)) continue;
        const int next = used | (1 << b);
        const double v = best[used] + cost[a * P + b];
        if (v < best[next]) {
          best[next] = v;
          choice[next] = static_cast<int8_t>(b);
        }
      }
    }
    int used = S - 1;
    for (int a = P - 1; a >= 0; --a) {
      corr[a] = choice[used];
      used &= ~(1 << corr[a]);
    }
  } else {
    std::vector<bool> taken(P, false);
    for (int a = 0; a < P; ++a) {
      int bb = -1;
      for (int b = 0; b < P; ++b)
        if (!taken[b] && (bb < 0 || cost[a * P + b] < cost[a * P + bb])) bb = b;
      corr[a] = bb;
      taken[bb] = true;
    }
  }
  return corr;
}

ResampledPair resamplePair(const Skeleton& source, const Skeleton& target, const SkeletonMatch& m,
                           double sample_rate) {
  ResampledPair out;
  out.correspondence = correspondParts(source, target, m);
  MUGEN_CHECK(!out.correspondence.empty(), "skeleton resampling",
              "the skeletons do not match (invalid, or " << source.parts.size() << " vs "
                                                          << target.parts.size() << " parts)");
  const Eigen::Isometry3d source_from_target = m.sourceFromTarget();
  for (size_t k = 0; k < source.parts.size(); ++k) {
    const int n = resampledCount(source.parts[k].points.size(), sample_rate);
    out.parts_source.push_back(resamplePolyline(source.parts[k].points, n));
    auto t = resamplePolyline(target.parts[out.correspondence[k]].points, n);
    for (auto& p : t) p = (source_from_target * p.cast<double>()).cast<float>();
    out.parts_target.push_back(std::move(t));
  }
  return out;
}

}  // namespace mugen::link
