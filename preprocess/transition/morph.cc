#include "preprocess/transition/morph.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <tbb/parallel_for.h>

#include "core/error.h"
#include "preprocess/transition/point_grid.h"

namespace mugen::transition {

using Vec3 = Eigen::Vector3f;

SkeletonPath SkeletonPath::reversed() const {
  SkeletonPath r = *this;
  std::reverse(r.pos.begin(), r.pos.end());
  std::reverse(r.tangent.begin(), r.tangent.end());
  std::reverse(r.blend.begin(), r.blend.end());
  for (float& b : r.blend) b = 1 - b;
  return r;
}

SkeletonPath makePath(const std::vector<std::vector<std::vector<Vec3>>>& steps, const std::vector<float>& blend) {
  MUGEN_CHECK(steps.size() >= 2, "skeleton path", "needs at least two steps, has " << steps.size());
  MUGEN_CHECK(blend.size() == steps.size() && blend.front() == 0 && blend.back() == 1, "skeleton path",
              "needs a blend per step from 0 to 1");
  SkeletonPath path;
  path.blend = blend;
  for (size_t k = 0; k < steps[0].size(); ++k)
    for (size_t p = 0; p < steps[0][k].size(); ++p) path.part.push_back(static_cast<int>(k));
  for (size_t j = 0; j < steps.size(); ++j) {
    MUGEN_CHECK(steps[j].size() == steps[0].size(), "skeleton path",
                "step " << j << " has " << steps[j].size() << " parts, step 0 " << steps[0].size());
    std::vector<Vec3> pos, tan;
    for (size_t k = 0; k < steps[j].size(); ++k) {
      const auto& part = steps[j][k];
      MUGEN_CHECK(part.size() == steps[0][k].size(), "skeleton path",
                  "part " << k << " has " << part.size() << " points at step " << j << ", "
                          << steps[0][k].size() << " at step 0");
      for (size_t p = 0; p < part.size(); ++p) {
        pos.push_back(part[p]);
        // The chord over the neighbours on both sides: a thinned curve's single segments wobble.
        const size_t a = p > 0 ? p - 1 : 0, b = std::min(p + 1, part.size() - 1);
        Vec3 d = part[b] - part[a];
        tan.push_back(d.norm() > 1e-9f ? Vec3(d.normalized()) : Vec3::UnitZ());
      }
    }
    path.pos.push_back(std::move(pos));
    path.tangent.push_back(std::move(tan));
  }
  return path;
}

std::vector<int> followPoints(const Mesh& m, const std::vector<Vec3>& points, size_t* unfacing) {
  MUGEN_CHECK(!points.empty(), "transition", "the skeleton has no points to follow");
  MUGEN_CHECK(m.normals.size() == m.positions.size(), "transition", "the mesh needs vertex normals");
  std::vector<int> follow(m.positions.size(), 0);
  std::vector<uint8_t> fell_back(m.positions.size(), 0);
  tbb::parallel_for(size_t{0}, m.positions.size(), [&](size_t i) {
    const Vec3& v = m.positions[i];
    const Vec3& n = m.normals[i];
    float best = std::numeric_limits<float>::max(), best_any = best;
    int bi = -1, bi_any = 0;
    for (size_t j = 0; j < points.size(); ++j) {
      const Vec3 d = v - points[j];
      const float d2 = d.squaredNorm();
      if (d2 < best_any) {
        best_any = d2;
        bi_any = static_cast<int>(j);
      }
      if (d2 < best && n.dot(d) > 0) {
        best = d2;
        bi = static_cast<int>(j);
      }
    }
    follow[i] = bi >= 0 ? bi : bi_any;
    fell_back[i] = bi < 0;
  });
  if (unfacing)
    for (uint8_t f : fell_back) *unfacing += f;
  return follow;
}

std::vector<std::vector<uint32_t>> vertexAdjacency(const Mesh& m) {
  std::vector<std::vector<uint32_t>> adj(m.positions.size());
  for (const Triangle& t : m.triangles)
    for (int e = 0; e < 3; ++e) {
      adj[t[e]].push_back(t[(e + 1) % 3]);
      adj[t[(e + 1) % 3]].push_back(t[e]);
    }
  for (auto& a : adj) {
    std::sort(a.begin(), a.end());
    a.erase(std::unique(a.begin(), a.end()), a.end());
  }
  return adj;
}

int smoothingPasses(double reach, double edge) {
  if (!(edge > 0) || !(reach > 0)) return 0;
  return static_cast<int>(std::lround((reach / edge) * (reach / edge)));
}

namespace {

// Each pass moves every value halfway to its neighbours' mean (Vec3 or 3 x 4 matrices).
template <class T>
void smoothValues(const std::vector<std::vector<uint32_t>>& adj, int passes, std::vector<T>* values) {
  MUGEN_CHECK(adj.size() == values->size(), "mesh smoothing",
              values->size() << " values for " << adj.size() << " vertices");
  std::vector<T> tmp(values->size());
  for (int it = 0; it < passes; ++it) {
    const std::vector<T>& cur = *values;
    tbb::parallel_for(size_t{0}, cur.size(), [&](size_t i) {
      if (adj[i].empty()) {
        tmp[i] = cur[i];
        return;
      }
      T s = T::Zero();
      for (uint32_t j : adj[i]) s += cur[j];
      tmp[i] = 0.5f * cur[i] + 0.5f * s / static_cast<float>(adj[i].size());
    });
    values->swap(tmp);
  }
}

}  // namespace

void smoothOverMesh(const std::vector<std::vector<uint32_t>>& adj, int passes, std::vector<Vec3>* values) {
  smoothValues(adj, passes, values);
}

// Which skeleton points are trusted, and each point's place and turn at every step.
void OneWayMorph::trustPathPoints() {
  const SkeletonPath& path = path_;
  const MorphOptions& options = options_;
  const size_t last = path.steps() - 1, npts = path.points();
  // Why transported frames and not Eq. 16's motion direction: on carved hulls many skeleton
  // points hardly move (the trunk in a wave) or reverse (a swinging limb), and the direction of
  // motion then swings about the segment by up to half a turn between the first and last steps;
  // vertices 15 cm from the trunk's curve were flung by as much. Turning each frame by the
  // rotation that carries the point's tangent from the first step to the current one keeps the
  // reference method's frames where they are well defined (motion across the segment, in the
  // plane of its turn) and never twists where they are not.
  //
  // Carved hulls thin into skeletons with spurs and small loops, so the part correspondence of
  // two frames is often wrong in places (a head paired with a shin, a spur with a limb). A
  // part's pairing is trusted only where it is plausible: its points move, on average, no more
  // than trust_ratio times as far as the other skeleton's nearest points lie, plus trust_margin
  // (a limb that swings moves a few times that distance; a part paired with the wrong limb moves
  // tens of times). Vertices following an untrusted point neither predict their partner from it
  // nor ride it: they go straight.
  int parts = 0;
  for (int k : path.part) parts = std::max(parts, k + 1);
  std::vector<double> moved(parts, 0), near(parts, 0);
  std::vector<int> count(parts, 0);
  for (size_t i = 0; i < npts; ++i) {
    float nn = std::numeric_limits<float>::max();
    for (const Vec3& q : path.pos[last]) nn = std::min(nn, (q - path.pos[0][i]).norm());
    moved[path.part[i]] += (path.pos[last][i] - path.pos[0][i]).norm();
    near[path.part[i]] += nn;
    ++count[path.part[i]];
  }
  trusted_.assign(npts, 0);
  for (size_t i = 0; i < npts; ++i) {
    const int k = path.part[i];
    const bool part_ok = moved[k] <= options.trust_ratio * near[k] + options.trust_margin * count[k];
    const float turn = std::acos(std::clamp(path.tangent[0][i].dot(path.tangent[last][i]), -1.0f, 1.0f));
    trusted_[i] = part_ok && turn <= options.max_turn;
  }
  origin_.assign(path.steps(), std::vector<Vec3>(npts));
  turn_.assign(path.steps(), std::vector<Eigen::Quaternionf>(npts, Eigen::Quaternionf::Identity()));
  for (size_t j = 0; j < path.steps(); ++j) {
    const float t = path.blend[j];
    for (size_t i = 0; i < npts; ++i) {
      if (trusted_[i]) {
        origin_[j][i] = path.pos[j][i];
        turn_[j][i] = Eigen::Quaternionf::FromTwoVectors(path.tangent[0][i], path.tangent[j][i]);
      } else {
        origin_[j][i] = (1 - t) * path.pos[0][i] + t * path.pos[last][i];
      }
    }
  }

}

// The landing of from's vertices on `to`: options.rounds of partner search and smoothing.
std::vector<Vec3> OneWayMorph::landOn(const Mesh& from, const Mesh& to, const PointGrid& all, int field_passes) const {
  const MorphOptions& options = options_;
  const size_t last = path_.steps() - 1;
  // Partners, both ways, as in non-rigid ICP: each vertex is drawn to the nearest target vertex
  // facing its way, and each target vertex draws the vertex nearest to it, so that every part of
  // the target gets covered (one-way nearest partners bunch up on the near side of a limb and
  // leave the rest of the target bare: hulls lost up to 13 % of their volume half way). The
  // first round starts from where each vertex would be if it moved rigidly with its (trusted)
  // skeleton point; later rounds from the smoothed landings of the round before.
  const size_t n = from.positions.size();
  std::vector<Vec3> guess(n), guess_normal(n), disp(n);
  for (size_t i = 0; i < n; ++i) {
    const int g = follow_[i];
    const Vec3& v = from.positions[i];
    guess[i] = trusted_[g] ? Vec3(origin_[last][g] + turn_[last][g] * (v - origin_[0][g])) : v;
    guess_normal[i] = trusted_[g] ? Vec3(turn_[last][g] * from.normals[i]) : from.normals[i];
  }
  // The field smoothed is the correction to the skeleton's rigid carry, not the whole
  // displacement: smoothing a turning limb's displacement to a constant would undo its turn.
  const std::vector<Vec3> carried = guess;
  std::vector<Vec3> correction(n);
  for (int round = 0; round < options.rounds; ++round) {
    const PointGrid guesses(guess, options.grid_cell);
    std::vector<int64_t> drawn(to.positions.size());
    tbb::parallel_for(size_t{0}, to.positions.size(), [&](size_t u) {
      drawn[u] = guesses.nearest(to.positions[u], [&](uint32_t i) { return guess_normal[i].dot(to.normals[u]) > 0; });
    });
    std::vector<Vec3> sum(n, Vec3::Zero());
    std::vector<int> count(n, 0);
    for (size_t u = 0; u < to.positions.size(); ++u)
      if (drawn[u] >= 0) {
        sum[drawn[u]] += to.positions[u] - guess[drawn[u]];
        ++count[drawn[u]];
      }
    tbb::parallel_for(size_t{0}, n, [&](size_t i) {
      int64_t w = all.nearest(guess[i], [&](uint32_t u) { return to.normals[u].dot(guess_normal[i]) > 0; });
      if (w < 0) w = all.nearest(guess[i]);
      correction[i] = guess[i] - carried[i] + (to.positions[w] - guess[i] + sum[i]) / static_cast<float>(1 + count[i]);
    });
    // Nearest partners are many-to-one and jump where the two meshes' part boundaries
    // disagree; smoothing the field makes neighbours land together.
    // Coarse to fine: the first rounds smooth over whole limbs (passes grow as the square of the
    // reach), so that a part that moved far is carried as a piece; the last over a few rings.
    const double u = options.rounds > 1 ? static_cast<double>(round) / (options.rounds - 1) : 1.0;
    const int first = smoothingPasses(options.first_field_reach, edge_);
    const int passes = static_cast<int>(std::lround(
        first * std::pow(static_cast<double>(field_passes) / std::max(1, first), u)));
    smoothOverMesh(adjacency_, passes, &correction);
    for (size_t i = 0; i < n; ++i) disp[i] = carried[i] + correction[i] - from.positions[i];
    // Where neighbours follow different skeleton points (an armpit) their carries differ; a
    // light smoothing of the whole displacement joins them.
    smoothOverMesh(adjacency_, field_passes, &disp);
    for (size_t i = 0; i < n; ++i) guess[i] = from.positions[i] + disp[i];
    if (round + 1 < options.rounds) {
      // Normals of the landed surface for the next round.
      Mesh landed;
      landed.positions = guess;
      landed.triangles = from.triangles;
      landed.computeNormals();
      guess_normal = landed.normals;
    }
  }
  return guess;
}

OneWayMorph::OneWayMorph(const Mesh& from, const Mesh& to, const SkeletonPath& path, const MorphOptions& options)
    : start_(from.positions), path_(path), options_(options) {
  MUGEN_CHECK(path.steps() >= 2 && path.points() > 0, "transition", "the skeleton path is empty");
  MUGEN_CHECK(!from.positions.empty() && !to.positions.empty(), "transition", "a mesh is empty");
  MUGEN_CHECK(to.normals.size() == to.positions.size(), "transition", "the target mesh needs vertex normals");
  const size_t last = path.steps() - 1, n = from.positions.size();
  adjacency_ = vertexAdjacency(from);
  for (const Triangle& t : from.triangles)
    for (int e = 0; e < 3; ++e) edge_ += (from.positions[t[e]] - from.positions[t[(e + 1) % 3]]).norm();
  edge_ /= std::max<size_t>(1, 3 * from.triangles.size());
  const int field_passes = smoothingPasses(options.field_reach, edge_);

  trustPathPoints();
  follow_ = followPoints(from, path.pos[0], &unfacing_);
  const PointGrid all(to.positions, options.grid_cell);
  // The smoothed field is the landing; it is not put back onto the target surface. Projected
  // (each vertex onto the tangent plane of its nearest target vertex) and relaxed there, landings
  // crumpled wherever part of the mesh had landed in the wrong place (an arm pressed onto the
  // trunk): up to 38 % more area than the surface they lay on, and the frames blended toward them
  // swelled half way (docs/transitions.md). Unprojected they lie 5-8 mm off the surface on
  // average, with areas within -8 to +5 % of its; the other half of the transition starts from
  // the target's own vertices anyway.
  landing_ = landOn(from, to, all, field_passes);
  if (options.blend_transforms) {
    landing_gap_ = blendedCarry(last);
    for (size_t i = 0; i < n; ++i) landing_gap_[i] = landing_[i] - landing_gap_[i];
  }
  partner_.resize(n);
  tbb::parallel_for(size_t{0}, n, [&](size_t i) { partner_[i] = static_cast<uint32_t>(all.nearest(landing_[i])); });
}

size_t OneWayMorph::trustedPoints() const {
  size_t n = 0;
  for (uint8_t t : trusted_) n += t;
  return n;
}

std::vector<Vec3> OneWayMorph::blendedCarry(size_t j) const {
  // Each vertex's own offsets from its point (Eq. 17's blend, in the first step's orientation)
  // placed at the first step, then moved by the blend of its neighbourhood's point motions:
  // x -> R x + (o_j - R o_0) per point, R the point's turn; 3 x 4 matrices smoothed over the mesh.
  const size_t last = path_.steps() - 1, n = start_.size();
  const float t = path_.blend[j];
  std::vector<Vec3> rest(n);
  using Affine = Eigen::Matrix<float, 3, 4>;
  std::vector<Affine> field(n);
  tbb::parallel_for(size_t{0}, n, [&](size_t i) {
    const int g = follow_[i];
    const Vec3 a = start_[i] - origin_[0][g];
    const Vec3 b = turn_[last][g].conjugate() * (landing_[i] - origin_[last][g]);
    rest[i] = origin_[0][g] + (1 - t) * a + t * b;
    const Eigen::Matrix3f r = turn_[j][g].toRotationMatrix();
    field[i].leftCols<3>() = r;
    field[i].col(3) = origin_[j][g] - r * origin_[0][g];
  });
  smoothValues(adjacency_, smoothingPasses(options_.path_reach, edge_), &field);
  std::vector<Vec3> out(n);
  tbb::parallel_for(size_t{0}, n, [&](size_t i) { out[i] = field[i].leftCols<3>() * rest[i] + field[i].col(3); });
  return out;
}

std::vector<Vec3> OneWayMorph::positionsAt(size_t j) const {
  const size_t last = path_.steps() - 1;
  MUGEN_CHECK(j <= last, "transition", "step " << j << " of " << last);
  if (j == 0) return start_;
  if (j == last) return landing_;
  const float t = path_.blend[j];
  if (options_.blend_transforms) {
    std::vector<Vec3> p = blendedCarry(j);
    for (size_t i = 0; i < p.size(); ++i) p[i] += t * landing_gap_[i];
    return p;
  }
  const size_t n = start_.size();
  std::vector<Vec3> straight(n), dev(n);
  tbb::parallel_for(size_t{0}, n, [&](size_t i) {
    const int g = follow_[i];
    // Eq. 17-18 in transported frames: both ends' offsets from the point, in the first step's
    // orientation, blended, then turned and placed with the point at step j.
    const Vec3 a = start_[i] - origin_[0][g];
    const Vec3 b = turn_[last][g].conjugate() * (landing_[i] - origin_[last][g]);
    const Vec3 p = origin_[j][g] + turn_[j][g] * ((1 - t) * a + t * b);
    straight[i] = (1 - t) * start_[i] + t * landing_[i];
    dev[i] = p - straight[i];
  });
  smoothOverMesh(adjacency_, smoothingPasses(options_.path_reach, edge_), &dev);
  for (size_t i = 0; i < n; ++i) straight[i] += dev[i];
  return straight;
}

}  // namespace mugen::transition
