// Test helper: clips motion0..motionN-1 of `frames` frames each with a loop per clip (frames-5 back
// to frame 2), written with their graph.json into a folder; the caller adds the ways between them.
#pragma once

#include <functional>
#include <string>

#include "core/clip.h"
#include "core/graph.h"

namespace mugen::test {

// mesh(f, c): clip c's frame f. more(g, self): called after each clip's loop `self` is added, to add
// that clip's other transitions (in this order, so transition indices stay as the callers expect).
inline void writeLoopGraph(const std::string& dir, int nclips, uint32_t frames,
                           const std::function<Mesh(uint32_t, int)>& mesh,
                           const std::function<void(MotionGraph&, const Transition&)>& more) {
  MotionGraph g;
  for (int c = 0; c < nclips; ++c) {
    const std::string name = "motion" + std::to_string(c);
    ClipWriter w(dir + "/" + name + ".clip", name, 30);
    for (uint32_t f = 0; f < frames; ++f) {
      ClipFrame cf;
      cf.mesh = mesh(f, c);
      cf.source_frame = f;
      cf.timestamp = f / 30.0;
      w.append(cf);
    }
    w.finish();
    g.clips.push_back({name, name + ".clip", frames, 30});
  }
  for (int c = 0; c < nclips; ++c) {
    Transition self;
    self.from_clip = c;
    self.from_frame = frames - 5;
    self.to_clip = c;
    self.to_frame = 2;
    g.transitions.push_back(self);
    g.loops.push_back({c, static_cast<int>(g.transitions.size() - 1)});
    more(g, self);
  }
  g.save(dir + "/graph.json");
}

}  // namespace mugen::test
