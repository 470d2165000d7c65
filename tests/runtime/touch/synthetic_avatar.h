// A small synthetic performer for touch tests and the touch benchmark: boxes for torso, head,
// arms held out sideways and legs, with an unlabelled five-part skeleton (one junction at the
// chest, endpoints at the head top, both hands and both feet). It faces -y (toward the default
// viewer), so its right hand is at -x. Two motions, "idle" and "wave", joined by cuts.
#pragma once

#include <string>

#include "core/clip.h"
#include "core/graph.h"

namespace mugen::test::touch {

inline void addBox(Mesh& m, const Eigen::Vector3f& lo, const Eigen::Vector3f& hi) {
  const auto base = static_cast<uint32_t>(m.positions.size());
  for (int i = 0; i < 8; ++i)
    m.positions.push_back({(i & 1) ? hi.x() : lo.x(), (i & 2) ? hi.y() : lo.y(), (i & 4) ? hi.z() : lo.z()});
  const uint32_t t[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                             {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (const auto& tri : t) m.triangles.push_back({base + tri[0], base + tri[1], base + tri[2]});
  for (int i = 0; i < 8; ++i) m.colors.push_back(Rgb{180, 120, 90});
}

constexpr float kRightHandX = -0.75f;  // the right arm's box ends here
constexpr float kHandZ = 1.35f;

inline ClipFrame avatarFrame() {
  ClipFrame f;
  addBox(f.mesh, {-0.15f, -0.1f, 0.8f}, {0.15f, 0.1f, 1.4f});   // torso
  addBox(f.mesh, {-0.1f, -0.1f, 1.45f}, {0.1f, 0.1f, 1.7f});    // head
  addBox(f.mesh, {kRightHandX, -0.05f, 1.3f}, {-0.15f, 0.05f, 1.4f});  // right arm
  addBox(f.mesh, {0.15f, -0.05f, 1.3f}, {0.75f, 0.05f, 1.4f});  // left arm
  addBox(f.mesh, {-0.15f, -0.07f, 0.0f}, {-0.05f, 0.07f, 0.8f});  // right leg
  addBox(f.mesh, {0.05f, -0.07f, 0.0f}, {0.15f, 0.07f, 0.8f});   // left leg
  f.mesh.computeNormals();
  Skeleton& s = f.skeleton;
  s.nodes.push_back({Eigen::Vector3f(0, 0, 1.1f), SkeletonNode::Kind::kJunction});
  const Eigen::Vector3f ends[5] = {{0, 0, 1.65f}, {-0.7f, 0, kHandZ}, {0.7f, 0, kHandZ}, {-0.1f, 0, 0.05f},
                                   {0.1f, 0, 0.05f}};
  // Listed in an order unrelated to the names, so the naming is by geometry.
  for (int i : {3, 0, 2, 4, 1}) {
    s.nodes.push_back({ends[i], SkeletonNode::Kind::kEndpoint});
    SkeletonPart p;
    p.start_node = 0;
    p.end_node = static_cast<int>(s.nodes.size() - 1);
    for (int k = 0; k <= 4; ++k) p.points.push_back(s.nodes[0].position + (ends[i] - s.nodes[0].position) * (k / 4.0f));
    s.parts.push_back(p);
  }
  return f;
}

// Writes idle.clip, wave.clip (`frames` frames each at 30 fps) and graph.json into `dir`:
// idle loops (frames-5 -> 2) and cuts to wave at frames 30 and 75; wave loops and cuts back to
// idle at frame 45.
inline void writeAvatarGraph(const std::string& dir, uint32_t frames = 90) {
  MotionGraph g;
  const ClipFrame base = avatarFrame();
  for (const std::string name : {"idle", "wave"}) {
    ClipWriter w(dir + "/" + name + ".clip", name, 30);
    for (uint32_t f = 0; f < frames; ++f) {
      ClipFrame cf = base;
      cf.source_frame = f;
      cf.timestamp = f / 30.0;
      w.append(cf);
    }
    w.finish();
    g.clips.push_back({name, name + ".clip", frames, 30});
  }
  auto cut = [&](int from, uint32_t ff, int to, uint32_t tf) {
    Transition t;
    t.from_clip = from;
    t.from_frame = ff;
    t.to_clip = to;
    t.to_frame = tf;
    g.transitions.push_back(t);
    return static_cast<int>(g.transitions.size() - 1);
  };
  g.loops.push_back({0, cut(0, frames - 5, 0, 2)});
  g.loops.push_back({1, cut(1, frames - 5, 1, 2)});
  cut(0, 30, 1, 3);
  cut(0, 75, 1, 3);
  cut(1, 45, 0, 3);
  g.save(dir + "/graph.json");
}

}  // namespace mugen::test::touch
