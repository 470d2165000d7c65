// graph.json: the motion graph. Layout in docs/formats.md ("Motion graph").
#include "core/graph.h"

#include <cmath>
#include <nlohmann/json.hpp>
#include <set>

#include "core/error.h"
#include "core/fileio.h"

namespace mugen {

Eigen::Isometry3d sourceFromTarget(double yaw, const Eigen::Vector3d& translation) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  Eigen::Isometry3d m = Eigen::Isometry3d::Identity();
  m.linear() << c, -s, 0, s, c, 0, 0, 0, 1;
  m.translation() = translation;
  return m;
}
namespace {

constexpr int kGraphVersion = 1;
using json = nlohmann::json;

// Field access that names the field path in every error.
class Fields {
 public:
  Fields(const json& j, std::string where, std::string prefix)
      : j_(j), where_(std::move(where)), prefix_(std::move(prefix)) {
    MUGEN_CHECK(j_.is_object(), loc(""), "is not a JSON object");
  }
  std::string loc(const std::string& key) const {
    std::string f = prefix_;
    if (!key.empty()) f += (f.empty() ? "" : ".") + key;
    return where_ + (f.empty() ? "" : " field " + f);
  }
  bool has(const char* key) const { return j_.contains(key); }
  const json& at(const char* key) const {
    MUGEN_CHECK(j_.contains(key), loc(""), "missing field '" << key << "'");
    return j_[key];
  }
  std::string str(const char* key, bool allow_empty = true) const {
    const json& v = at(key);
    MUGEN_CHECK(v.is_string(), loc(key), "is not a string");
    std::string s = v.get<std::string>();
    MUGEN_CHECK(allow_empty || !s.empty(), loc(key), "is empty");
    return s;
  }
  double num(const char* key) const {
    const json& v = at(key);
    MUGEN_CHECK(v.is_number(), loc(key), "is not a number");
    const double d = v.get<double>();
    MUGEN_CHECK(std::isfinite(d), loc(key), "is not finite");
    return d;
  }
  int64_t integer(const char* key, int64_t lo, int64_t hi) const {
    const json& v = at(key);
    MUGEN_CHECK(v.is_number_integer(), loc(key), "is not an integer");
    const int64_t i = v.is_number_unsigned() && v.get<uint64_t>() > uint64_t(INT64_MAX)
                          ? INT64_MAX
                          : v.get<int64_t>();
    MUGEN_CHECK(i >= lo && i <= hi, loc(key), i << " is outside [" << lo << ", " << hi << "]");
    return i;
  }

 private:
  const json& j_;
  std::string where_, prefix_;
};

std::string idx(const char* name, size_t i) { return std::string(name) + "[" + std::to_string(i) + "]"; }

const json& arrayField(const json& root, const char* key, const std::string& where, bool required) {
  static const json kEmpty = json::array();
  if (!root.contains(key)) {
    MUGEN_CHECK(!required, where, "missing field '" << key << "'");
    return kEmpty;
  }
  MUGEN_CHECK(root[key].is_array(), where + " field " + key, "is not an array");
  return root[key];
}

// Calls each(fields) for every element of root's array `key` (absent and not required: none).
template <typename F>
void forEachElement(const json& root, const char* key, const std::string& path, bool required, F&& each) {
  const json& a = arrayField(root, key, path, required);
  for (size_t i = 0; i < a.size(); ++i) each(Fields(a[i], path, idx(key, i)));
}

}  // namespace

int MotionGraph::clipIndex(const std::string& name) const {
  for (size_t i = 0; i < clips.size(); ++i)
    if (clips[i].name == name) return int(i);
  return -1;
}

void MotionGraph::validate(const std::string& where) const {
  std::set<std::string> names;
  for (size_t i = 0; i < clips.size(); ++i) {
    const GraphClip& c = clips[i];
    const std::string w = where + " field " + idx("clips", i);
    MUGEN_CHECK(!c.name.empty(), w + ".name", "is empty");
    MUGEN_CHECK(names.insert(c.name).second, w + ".name", "clip name '" << c.name << "' is used twice");
    MUGEN_CHECK(!c.file.empty(), w + ".file", "is empty");
    MUGEN_CHECK(c.frames > 0, w + ".frames", "a clip needs at least one frame");
    MUGEN_CHECK(std::isfinite(c.fps) && c.fps > 0, w + ".fps", c.fps << " is not positive");
  }
  const int nc = int(clips.size());
  for (size_t i = 0; i < transitions.size(); ++i) {
    const Transition& t = transitions[i];
    const std::string w = where + " field " + idx("transitions", i);
    MUGEN_CHECK(t.from_clip >= 0 && t.from_clip < nc, w + ".from_clip",
                "clip index " << t.from_clip << " is out of range (" << nc << " clips)");
    MUGEN_CHECK(t.to_clip >= 0 && t.to_clip < nc, w + ".to_clip",
                "clip index " << t.to_clip << " is out of range (" << nc << " clips)");
    MUGEN_CHECK(t.from_frame < clips[t.from_clip].frames, w + ".from_frame",
                t.from_frame << " is past the end of clip '" << clips[t.from_clip].name << "' ("
                             << clips[t.from_clip].frames << " frames)");
    MUGEN_CHECK(t.to_frame < clips[t.to_clip].frames, w + ".to_frame",
                t.to_frame << " is past the end of clip '" << clips[t.to_clip].name << "' ("
                           << clips[t.to_clip].frames << " frames)");
    MUGEN_CHECK(std::isfinite(t.cost) && t.cost >= 0, w + ".cost", t.cost << " is not a finite non-negative cost");
    MUGEN_CHECK(t.translation.allFinite(), w + ".translation", "is not finite");
    MUGEN_CHECK(std::isfinite(t.yaw), w + ".yaw", "is not finite");
    MUGEN_CHECK(t.clip_file.empty() == (t.length == 0), w + ".length",
                "a transition clip needs a length > 0 and a cut (no clip_file) length 0; got clip_file '"
                    << t.clip_file << "' and length " << t.length);
  }
  for (size_t i = 0; i < loops.size(); ++i) {
    const Loop& l = loops[i];
    const std::string w = where + " field " + idx("loops", i);
    MUGEN_CHECK(l.clip >= 0 && l.clip < nc, w + ".clip",
                "clip index " << l.clip << " is out of range (" << nc << " clips)");
    MUGEN_CHECK(l.transition >= 0 && l.transition < int(transitions.size()), w + ".transition",
                "transition index " << l.transition << " is out of range (" << transitions.size()
                                    << " transitions)");
    const Transition& t = transitions[l.transition];
    MUGEN_CHECK(t.from_clip == l.clip && t.to_clip == l.clip, w + ".transition",
                "transition " << l.transition << " does not lead from clip '" << clips[l.clip].name
                              << "' back into it");
  }
  if (!wait.empty()) {
    MUGEN_CHECK(wait.size() == clips.size(), where + " field wait",
                "has " << wait.size() << " rows for " << nc << " clips");
    for (int c = 0; c < nc; ++c) {
      MUGEN_CHECK(wait[c].size() == clips[c].frames, where + " field " + idx("wait", c),
                  "has " << wait[c].size() << " frames, clip '" << clips[c].name << "' has "
                         << clips[c].frames);
      for (size_t f = 0; f < wait[c].size(); ++f) {
        const std::string w = where + " field " + idx("wait", c) + "[" + std::to_string(f) + "]";
        MUGEN_CHECK(wait[c][f].size() == clips.size(), w,
                    "has " << wait[c][f].size() << " entries for " << nc << " clips");
        for (int d = 0; d < nc; ++d)
          MUGEN_CHECK(wait[c][f][d] >= -1, w + "[" + std::to_string(d) + "]",
                      wait[c][f][d] << " is below -1 (unreachable)");
        MUGEN_CHECK(wait[c][f][c] == 0, w + "[" + std::to_string(c) + "]",
                    "the wait for the clip already playing must be 0, not " << wait[c][f][c]);
      }
    }
  }
}

MotionGraph MotionGraph::load(const std::string& path) {
  const json root = readJsonFile(path);
  MUGEN_CHECK(root.is_object(), path, "graph.json is not a JSON object");
  const Fields top(root, path, "");
  MUGEN_CHECK(top.str("format") == "mugen-graph", top.loc("format"),
              "is not 'mugen-graph' (not a motion graph file)");
  const int64_t version = top.integer("version", 1, INT32_MAX);
  MUGEN_CHECK(version <= kGraphVersion, top.loc("version"),
              "graph version " << version << " is newer than this build reads (" << kGraphVersion << ")");
  MotionGraph g;
  forEachElement(root, "clips", path, true, [&](const Fields& f) {
    GraphClip c;
    c.name = f.str("name", false);
    c.file = f.str("file", false);
    c.frames = uint32_t(f.integer("frames", 1, UINT32_MAX));
    c.fps = f.num("fps");
    g.clips.push_back(std::move(c));
  });
  auto clipRef = [&](const Fields& f, const char* key) {
    const std::string name = f.str(key, false);
    const int c = g.clipIndex(name);
    MUGEN_CHECK(c >= 0, f.loc(key), "names no clip in 'clips': '" << name << "'");
    return c;
  };
  forEachElement(root, "transitions", path, false, [&](const Fields& f) {
    Transition t;
    t.from_clip = clipRef(f, "from_clip");
    t.from_frame = uint32_t(f.integer("from_frame", 0, UINT32_MAX));
    t.to_clip = clipRef(f, "to_clip");
    t.to_frame = uint32_t(f.integer("to_frame", 0, UINT32_MAX));
    t.cost = f.num("cost");
    const json& tr = f.at("translation");
    MUGEN_CHECK(tr.is_array() && tr.size() == 3, f.loc("translation"), "is not an array of 3 numbers");
    for (int k = 0; k < 3; ++k) {
      MUGEN_CHECK(tr[k].is_number(), f.loc("translation"), "element " << k << " is not a number");
      t.translation[k] = tr[k].get<double>();
    }
    t.yaw = f.num("yaw");
    if (f.has("clip_file")) t.clip_file = f.str("clip_file");
    if (f.has("length")) t.length = uint32_t(f.integer("length", 0, UINT32_MAX));
    g.transitions.push_back(std::move(t));
  });
  forEachElement(root, "loops", path, false, [&](const Fields& f) {
    Loop l;
    l.clip = clipRef(f, "clip");
    l.transition = int(f.integer("transition", 0, INT32_MAX));
    g.loops.push_back(l);
  });
  if (root.contains("wait")) {
    const json& jw = root["wait"];
    MUGEN_CHECK(jw.is_array(), path + " field wait", "is not an array");
    g.wait.resize(jw.size());
    for (size_t c = 0; c < jw.size(); ++c) {
      MUGEN_CHECK(jw[c].is_array(), path + " field " + idx("wait", c), "is not an array");
      g.wait[c].resize(jw[c].size());
      for (size_t fr = 0; fr < jw[c].size(); ++fr) {
        const std::string w = path + " field " + idx("wait", c) + "[" + std::to_string(fr) + "]";
        MUGEN_CHECK(jw[c][fr].is_array(), w, "is not an array");
        for (size_t d = 0; d < jw[c][fr].size(); ++d) {
          const json& v = jw[c][fr][d];
          MUGEN_CHECK(v.is_number_integer() && v.get<int64_t>() >= -1 && v.get<int64_t>() <= INT32_MAX,
                      w + "[" + std::to_string(d) + "]", "is not an integer >= -1");
          g.wait[c][fr].push_back(int32_t(v.get<int64_t>()));
        }
      }
    }
  }
  g.validate(path);
  return g;
}

void MotionGraph::save(const std::string& path) const {
  validate(path);
  json root;
  root["format"] = "mugen-graph";
  root["version"] = kGraphVersion;
  root["clips"] = json::array();
  for (const auto& c : clips)
    root["clips"].push_back({{"name", c.name}, {"file", c.file}, {"frames", c.frames}, {"fps", c.fps}});
  root["transitions"] = json::array();
  for (const auto& t : transitions) {
    json jt = {{"from_clip", clips[t.from_clip].name},
               {"from_frame", t.from_frame},
               {"to_clip", clips[t.to_clip].name},
               {"to_frame", t.to_frame},
               {"cost", t.cost},
               {"translation", {t.translation.x(), t.translation.y(), t.translation.z()}},
               {"yaw", t.yaw},
               {"clip_file", t.clip_file},
               {"length", t.length}};
    root["transitions"].push_back(std::move(jt));
  }
  root["loops"] = json::array();
  for (const auto& l : loops) root["loops"].push_back({{"clip", clips[l.clip].name}, {"transition", l.transition}});
  // The wait table is not stored: the player computes its own (core/graph_paths.h), with the
  // clips it could not stream left out.
  writeJsonAtomic(path, root);
}

}  // namespace mugen
