#include "preprocess/transition/transition_builder.h"

#include <Eigen/Geometry>
#include <filesystem>
#include <numeric>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <spdlog/spdlog.h>

#include "core/error.h"
#include "core/fileio.h"
#include "core/report.h"
#include "preprocess/link/match.h"

namespace fs = std::filesystem;

namespace mugen::transition {

Mesh alignMesh(const Mesh& m, const Eigen::Isometry3d& source_from_target) {
  Mesh out = m;
  const Eigen::Matrix3f r = source_from_target.linear().cast<float>();
  const Eigen::Vector3f tr = source_from_target.translation().cast<float>();
  for (auto& p : out.positions) p = r * p + tr;
  for (auto& n : out.normals) n = r * n;
  return out;
}

TransitionClipBuilder::TransitionClipBuilder(std::string graph_dir, BuilderOptions options)
    : dir_(std::move(graph_dir)), options_(options) {
  std::error_code ec;
  fs::create_directories(fs::path(dir_) / "transitions", ec);
  MUGEN_CHECK(fs::is_directory(fs::path(dir_) / "transitions"), dir_ + "/transitions",
              "cannot create the folder" << (ec ? ": " + ec.message() : ""));
}

const ClipReader& TransitionClipBuilder::reader(const MotionGraph& graph, int clip) {
  auto it = readers_.find(clip);
  if (it != readers_.end()) return *it->second;
  const fs::path p = fs::path(dir_) / graph.clips.at(clip).file;
  auto r = std::make_unique<ClipReader>(p.string());
  return *(readers_[clip] = std::move(r));
}

void TransitionClipBuilder::build(const MotionGraph& graph, size_t index, Transition& t) {
  const Stopwatch sw;
  const std::string where = "transition " + std::to_string(index) + " (" + graph.clips[t.from_clip].name +
                            " frame " + std::to_string(t.from_frame) + " -> " + graph.clips[t.to_clip].name +
                            " frame " + std::to_string(t.to_frame) + ")";
  const ClipFrame a = reader(graph, t.from_clip).read(t.from_frame);
  const ClipFrame b = reader(graph, t.to_clip).read(t.to_frame);
  MUGEN_CHECK(a.skeleton.valid && b.skeleton.valid, where, "an endpoint's skeleton failed; it cannot be joined");

  link::SkeletonMatch m;
  m.matched = true;
  m.yaw = t.yaw;
  m.translation = t.translation;
  const link::ResampledPair rp = link::resamplePair(a.skeleton, b.skeleton, m, options_.sample_rate);
  PartPairs pairs;
  pairs.source = rp.parts_source;
  pairs.target = rp.parts_target;
  for (const SkeletonPart& p : a.skeleton.parts) {
    pairs.source_start_node.push_back(p.start_node);
    pairs.source_end_node.push_back(p.end_node);
  }
  orientTargetParts(&pairs);
  const Mesh target = alignMesh(b.mesh, t.sourceFromTarget());
  // The link step plans each transition's length from how far apart its poses are
  // (link/pacing.h); without a plan the options' fixed count.
  TransitionOptions interpolation = options_.interpolation;
  if (t.length > 0) interpolation.frames = static_cast<int>(t.length);
  const TransitionFrames frames = interpolateTransition(a.mesh, target, pairs, interpolation);

  char name[64];
  std::snprintf(name, sizeof name, "transitions/t_%04zu", index);
  const std::string clip_rel = std::string(name) + ".clip";
  {
    ClipWriter w((fs::path(dir_) / clip_rel).string(),
                 graph.clips[t.from_clip].name + "@" + std::to_string(t.from_frame) + "->" +
                     graph.clips[t.to_clip].name + "@" + std::to_string(t.to_frame),
                 graph.clips[t.from_clip].fps);
    for (size_t k = 0; k < frames.meshes.size(); ++k) {
      ClipFrame cf;
      cf.mesh = frames.meshes[k];
      cf.skeleton = frames.skeletons[k];
      cf.timestamp = a.timestamp + (k + 1) / graph.clips[t.from_clip].fps;
      cf.source_frame = t.from_frame;
      w.append(cf);
    }
    w.finish();
  }
  t.clip_file = clip_rel;
  t.length = static_cast<uint32_t>(frames.meshes.size());
  std::error_code ec;
  const auto size = fs::file_size(fs::path(dir_) / clip_rel, ec);
  bytes_ += ec ? 0 : size;
  shortest_ = built_ ? std::min(shortest_, t.length) : t.length;
  longest_ = std::max(longest_, t.length);

  if (options_.strips && !a.mesh.empty() && !target.empty()) {
    std::vector<const Mesh*> meshes = {&a.mesh};
    std::vector<std::string> labels = {graph.clips[t.from_clip].name + " " + std::to_string(t.from_frame)};
    for (size_t k = 0; k < frames.meshes.size(); ++k) {
      meshes.push_back(&frames.meshes[k]);
      char l[32];
      std::snprintf(l, sizeof l, "t=%.2f", frames.t[k]);
      labels.push_back(l);
    }
    meshes.push_back(&target);
    labels.push_back(graph.clips[t.to_clip].name + " " + std::to_string(t.to_frame));
    const auto png = renderStripPng(meshes, labels, 120, 200);
    writeFileAtomic((fs::path(dir_) / (std::string(name) + ".png")).string(),
                    std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
  }
  ++built_;
  frames_ += frames.meshes.size();
  unfacing_ += frames.unfacing_vertices;
  seconds_ += sw.seconds();
}

nlohmann::json TransitionClipBuilder::report() const {
  return {{"transition_clips", built_},
          {"frames", frames_},
          {"frames_per_transition_least", shortest_},
          {"frames_per_transition_most", longest_},
          {"frames_per_transition_mean", built_ ? static_cast<double>(frames_) / built_ : 0.0},
          {"clip_bytes", bytes_},
          {"vertices_without_facing_point", unfacing_},
          {"seconds", seconds_}};
}

std::vector<uint8_t> renderStripPng(const std::vector<const Mesh*>& meshes,
                                    const std::vector<std::string>& labels, int tw, int th) {
  // One scale for every tile so that sizes compare: fit the union of the bounds.
  Eigen::AlignedBox3f box;
  for (const Mesh* m : meshes)
    for (const auto& p : m->positions) box.extend(p);
  const Eigen::Vector3f c = box.center();
  const float extent = std::max({box.sizes().x(), box.sizes().z(), 1e-3f});
  const float scale = 0.9f * std::min(tw, th - 20) / extent;
  cv::Mat strip(th, tw * static_cast<int>(meshes.size()), CV_8UC3, cv::Scalar(40, 36, 32));
  const Eigen::Vector3f light = Eigen::Vector3f(0.3f, -1.0f, 0.5f).normalized();
  for (size_t i = 0; i < meshes.size(); ++i) {
    const Mesh& m = *meshes[i];
    std::vector<size_t> order(m.triangles.size());
    std::iota(order.begin(), order.end(), 0);
    std::vector<float> depth(m.triangles.size());
    for (size_t k = 0; k < m.triangles.size(); ++k) {
      const auto& tr = m.triangles[k];
      depth[k] = m.positions[tr[0]].y() + m.positions[tr[1]].y() + m.positions[tr[2]].y();
    }
    // Painter's order: the viewer is at -Y looking along +Y, so larger y is farther.
    std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return depth[a] > depth[b]; });
    const int ox = static_cast<int>(i) * tw;
    for (size_t k : order) {
      const auto& tr = m.triangles[k];
      const Eigen::Vector3f& p0 = m.positions[tr[0]];
      const Eigen::Vector3f n = (m.positions[tr[1]] - p0).cross(m.positions[tr[2]] - p0);
      if (n.y() >= 0) continue;  // facing away
      cv::Point pts[3];
      Eigen::Vector3f col = Eigen::Vector3f::Zero();
      for (int v = 0; v < 3; ++v) {
        const Eigen::Vector3f& p = m.positions[tr[v]];
        pts[v] = cv::Point(ox + static_cast<int>(tw / 2 + (p.x() - c.x()) * scale),
                           static_cast<int>(th / 2 + 10 - (p.z() - c.z()) * scale));
        if (m.colors.size() == m.positions.size())
          col += Eigen::Vector3f(m.colors[tr[v]][0], m.colors[tr[v]][1], m.colors[tr[v]][2]) / 3.0f;
        else
          col += Eigen::Vector3f(200, 200, 200) / 3.0f;
      }
      const float s = std::clamp(0.35f + 0.65f * std::abs(n.normalized().dot(light)), 0.0f, 1.0f);
      cv::fillConvexPoly(strip, pts, 3, cv::Scalar(col.z() * s, col.y() * s, col.x() * s), cv::LINE_AA);
    }
    if (i < labels.size())
      cv::putText(strip, labels[i], cv::Point(ox + 4, 14), cv::FONT_HERSHEY_SIMPLEX, 0.38,
                  cv::Scalar(230, 230, 230), 1, cv::LINE_AA);
  }
  std::vector<uint8_t> png;
  cv::imencode(".png", strip, png);
  return png;
}

}  // namespace mugen::transition
