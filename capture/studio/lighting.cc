#include "capture/studio/lighting.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace mugen::studio {

const std::array<Eigen::Vector2f, kPoissonTaps> kPoisson = {
    Eigen::Vector2f(-0.326f, -0.406f), Eigen::Vector2f(-0.840f, -0.074f),
    Eigen::Vector2f(-0.696f, 0.457f),  Eigen::Vector2f(-0.203f, 0.621f),
    Eigen::Vector2f(0.962f, -0.195f),  Eigen::Vector2f(0.473f, -0.480f),
    Eigen::Vector2f(0.519f, 0.767f),   Eigen::Vector2f(0.185f, -0.893f),
    Eigen::Vector2f(0.507f, 0.064f),   Eigen::Vector2f(0.896f, 0.412f),
    Eigen::Vector2f(-0.322f, -0.933f), Eigen::Vector2f(-0.792f, -0.598f)};

StudioLight StudioLight::forRoom(const Eigen::AlignedBox3d& box) {
  StudioLight l;
  const Eigen::Vector3d lo = box.min(), hi = box.max();
  const double inset = 0.6;
  for (int i = 0; i < 4; ++i)
    l.fill_pos[i] = Eigen::Vector3f(i & 1 ? hi.x() - inset : lo.x() + inset,
                                    i & 2 ? hi.y() - inset : lo.y() + inset, hi.z() - 0.1);
  return l;
}

ShadowProjection fitShadow(const StudioLight& light, const Mesh& caster, double softness_m) {
  const Eigen::Vector3d f = light.key_dir;
  const Eigen::Vector3d side =
      (std::abs(f.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX())
          .cross(f)
          .normalized();
  const Eigen::Vector3d up = f.cross(side);
  ShadowProjection s;
  s.light_from_world.row(0) = side;
  s.light_from_world.row(1) = up;
  s.light_from_world.row(2) = f;
  Eigen::AlignedBox3d box;
  for (const auto& p : caster.positions) box.extend(s.light_from_world * p.cast<double>());
  const double pad = 0.05 + 2 * softness_m;
  Eigen::Vector3d lo = box.min() - Eigen::Vector3d(pad, pad, 0.05);
  Eigen::Vector3d hi = box.max() + Eigen::Vector3d(pad, pad, 0.05);
  // Square texels: equal extents in x and y.
  const double ext = std::max(hi.x() - lo.x(), hi.y() - lo.y());
  const Eigen::Vector2d mid = (lo.head<2>() + hi.head<2>()) / 2;
  lo.head<2>() = mid - Eigen::Vector2d::Constant(ext / 2);
  hi.head<2>() = mid + Eigen::Vector2d::Constant(ext / 2);
  const Eigen::Vector3d scale = (hi - lo).cwiseInverse();
  s.shadow_from_world.topLeftCorner<3, 3>() = scale.asDiagonal() * s.light_from_world;
  s.shadow_from_world.topRightCorner<3, 1>() = -scale.cwiseProduct(lo);
  s.pcf_radius = softness_m / ext;
  s.lo = lo;
  s.hi = hi;
  return s;
}

Eigen::Vector3d irradiance(const StudioLight& light, const Eigen::Vector3d& p,
                           const Eigen::Vector3d& n, double key_visibility) {
  const double t = n.z() * 0.5 + 0.5;
  Eigen::Vector3d e = (1 - t) * light.ground_color.cast<double>() + t * light.sky_color.cast<double>();
  e += light.key_color.cast<double>() * std::max(n.dot(-light.key_dir), 0.0) * key_visibility;
  for (const Eigen::Vector3f& lamp : light.fill_pos) {
    const Eigen::Vector3d l = lamp.cast<double>() - p;
    const double d2 = l.squaredNorm();
    e += light.fill_color.cast<double>() * std::max(n.dot(l / std::sqrt(d2)), 0.0) / (1 + d2);
  }
  return e;
}

KeyShadowMap::KeyShadowMap(const Mesh& caster, const ShadowProjection& projection, int size)
    : proj_(projection), size_(size) {
  MUGEN_CHECK(size >= 1 && size <= 16384, "shadow map", "size " << size);
  depth_.assign(static_cast<size_t>(size) * size, 1.0f);
  // Texel coordinates with texel centres at integers (GL puts texel i's centre at (i + 0.5) / size).
  std::vector<Eigen::Vector3d> q(caster.positions.size());
  for (size_t i = 0; i < q.size(); ++i) {
    const Eigen::Vector4d c =
        proj_.shadow_from_world * caster.positions[i].cast<double>().homogeneous();
    q[i] = Eigen::Vector3d(c.x() * size - 0.5, c.y() * size - 0.5, c.z());
  }
  // Rows in parallel bands: each texel is written by one band only, so the map does not depend
  // on the thread count.
  constexpr int kBand = 64;
  const int bands = (size + kBand - 1) / kBand;
  std::vector<std::vector<uint32_t>> in_band(bands);
  for (size_t i = 0; i < caster.triangles.size(); ++i) {
    const Triangle& t = caster.triangles[i];
    const double ymin = std::min({q[t[0]].y(), q[t[1]].y(), q[t[2]].y()});
    const double ymax = std::max({q[t[0]].y(), q[t[1]].y(), q[t[2]].y()});
    if (!(ymax >= 0 && ymin <= size - 1)) continue;  // also drops NaN
    const int b0 = std::max(0, static_cast<int>(std::ceil(ymin))) / kBand;
    const int b1 = std::min(size - 1, static_cast<int>(std::floor(ymax))) / kBand;
    for (int b = b0; b <= b1; ++b) in_band[b].push_back(static_cast<uint32_t>(i));
  }
  tbb::parallel_for(0, bands, [&](int band) {
    const int band_y0 = band * kBand, band_y1 = std::min(size - 1, band_y0 + kBand - 1);
    for (uint32_t ti : in_band[band]) {
      const Triangle& t = caster.triangles[ti];
      const Eigen::Vector3d &a = q[t[0]], &b = q[t[1]], &c = q[t[2]];
      const double ymin = std::min({a.y(), b.y(), c.y()}), ymax = std::max({a.y(), b.y(), c.y()});
      const int y0 = std::max(band_y0, static_cast<int>(std::ceil(ymin)));
      const int y1 = std::min(band_y1, static_cast<int>(std::floor(ymax)));
      if (y0 > y1) continue;
      const double area = (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
      if (std::abs(area) < 1e-12) continue;
      // Edge functions e_k(x, y) = A_k x + B_k y + C_k, scaled so that e_k >= 0 inside for
      // either winding (GL draws the shadow pass without culling); z is affine in x and y.
      const double s = area > 0 ? 1.0 : -1.0;
      const Eigen::Vector3d* v[3] = {&a, &b, &c};
      double A[3], B[3], C[3];
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3d& p = *v[(k + 1) % 3];
        const Eigen::Vector3d& q = *v[(k + 2) % 3];
        A[k] = -s * (q.y() - p.y());
        B[k] = s * (q.x() - p.x());
        C[k] = -(A[k] * p.x() + B[k] * p.y());
      }
      const double inv = 1 / std::abs(area);
      // z = sum_k z_k e_k / |area| (e_k is the weight of vertex k times |area|).
      const double zx = (a.z() * A[0] + b.z() * A[1] + c.z() * A[2]) * inv;
      const double zy = (a.z() * B[0] + b.z() * B[1] + c.z() * B[2]) * inv;
      const double z0 = (a.z() * C[0] + b.z() * C[1] + c.z() * C[2]) * inv;
      for (int y = y0; y <= y1; ++y) {
        // The row's span where every edge function is >= 0.
        double lo = 0, hi = size - 1;
        bool empty = false;
        for (int k = 0; k < 3 && !empty; ++k) {
          const double rest = B[k] * y + C[k];
          if (A[k] > 0)
            lo = std::max(lo, -rest / A[k]);
          else if (A[k] < 0)
            hi = std::min(hi, -rest / A[k]);
          else
            empty = rest < 0;
        }
        if (empty) continue;
        const int x0 = static_cast<int>(std::ceil(lo)), x1 = static_cast<int>(std::floor(hi));
        float* row = depth_.data() + static_cast<size_t>(y) * size;
        double z = z0 + zy * y + zx * x0;
        for (int x = x0; x <= x1; ++x, z += zx)
          // GL clips at the near and far planes.
          if (z >= 0 && z <= 1) row[x] = std::min(row[x], static_cast<float>(z));
      }
    }
  });
}

double KeyShadowMap::compareBilinear(double u, double v, double ref) const {
  const double x = u * size_ - 0.5, y = v * size_ - 0.5;
  const double fx = std::floor(x), fy = std::floor(y);
  const double ax = x - fx, ay = y - fy;
  auto lit = [&](int xi, int yi) {
    xi = std::clamp(xi, 0, size_ - 1);
    yi = std::clamp(yi, 0, size_ - 1);
    return ref <= depth_[static_cast<size_t>(yi) * size_ + xi] ? 1.0 : 0.0;
  };
  const int x0 = static_cast<int>(fx), y0 = static_cast<int>(fy);
  return (1 - ay) * ((1 - ax) * lit(x0, y0) + ax * lit(x0 + 1, y0)) +
         ay * ((1 - ax) * lit(x0, y0 + 1) + ax * lit(x0 + 1, y0 + 1));
}

double KeyShadowMap::visibility(const Eigen::Vector3d& p, int taps) const {
  MUGEN_CHECK(taps >= 1 && taps <= kPoissonTaps, "shadow map", taps << " taps");
  const Eigen::Vector4d c = proj_.shadow_from_world * p.homogeneous();
  // The reference depth is what the shader compares: float, clamped to the far plane.
  const double ref = std::min(static_cast<double>(static_cast<float>(c.z())), 1.0);
  double sum = 0;
  for (int i = 0; i < taps; ++i)
    sum += compareBilinear(c.x() + kPoisson[i].x() * proj_.pcf_radius,
                           c.y() + kPoisson[i].y() * proj_.pcf_radius, ref);
  return sum / taps;
}

std::vector<Rgb> litActorColours(const Mesh& actor, const StudioLight& light,
                                 const ShadowSettings& shadow) {
  const size_t n = actor.positions.size();
  MUGEN_CHECK(actor.colors.size() == n, "lit colours",
              "the actor has " << actor.colors.size() << " colours for " << n << " vertices");
  MUGEN_CHECK(actor.normals.size() == n, "lit colours",
              "the actor has " << actor.normals.size() << " normals for " << n << " vertices");
  std::vector<Rgb> out(n);
  if (n == 0) return out;
  const ShadowProjection proj = fitShadow(light, actor, shadow.softness_m);
  const KeyShadowMap map(actor, proj, shadow.map_size);

  constexpr double kGamma = 1 / 2.2;
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 2048), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i < r.end(); ++i) {
      const Eigen::Vector3d p = actor.positions[i].cast<double>();
      Eigen::Vector3d nrm = actor.normals[i].cast<double>();
      const double len = nrm.norm();
      nrm = len > 1e-8 ? Eigen::Vector3d(nrm / len) : Eigen::Vector3d::UnitZ();
      const double v = map.visibility(p + nrm * kActorShadowOffsetM, kActorShadowTaps);
      const Eigen::Vector3d lit = irradiance(light, p, nrm, 1).array().pow(kGamma);
      const Eigen::Vector3d unlit = irradiance(light, p, nrm, 0).array().pow(kGamma);
      const Eigen::Vector3d e = unlit + (lit - unlit) * v;
      for (int k = 0; k < 3; ++k) {
        const double c = std::clamp(actor.colors[i][k] / 255.0 * e[k], 0.0, 1.0);
        out[i][k] = static_cast<uint8_t>(std::lround(c * 255));
      }
    }
  });
  return out;
}

}  // namespace mugen::studio
