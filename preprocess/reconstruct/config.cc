#include "preprocess/reconstruct/config.h"

#include <cmath>
#include <nlohmann/json.hpp>
#include <set>

#include "core/error.h"
#include "core/fileio.h"

namespace mugen::reconstruct {
namespace {

using nlohmann::json;

// Reads the keys of one JSON object, rejecting the ones nobody asked for: a misspelt threshold
// must not silently fall back to its default.
class Fields {
 public:
  Fields(const json& j, std::string where) : j_(j), where_(std::move(where)) {
    MUGEN_CHECK(j.is_object(), where_, "expected a JSON object");
  }
  ~Fields() noexcept(false) {
    if (std::uncaught_exceptions()) return;
    for (auto it = j_.begin(); it != j_.end(); ++it)
      MUGEN_CHECK(seen_.count(it.key()), where_ + "." + it.key(), "unknown key");
  }
  std::string at(const std::string& key) const { return where_ + "." + key; }
  const json* get(const std::string& key) {
    seen_.insert(key);
    auto it = j_.find(key);
    return it == j_.end() ? nullptr : &*it;
  }
  void number(const std::string& key, double* out, double lo, double hi) {
    if (const json* v = get(key)) {
      MUGEN_CHECK(v->is_number(), at(key), "expected a number");
      const double d = v->get<double>();
      MUGEN_CHECK(d >= lo && d <= hi, at(key), "value " << d << " outside [" << lo << ", " << hi
                                                         << "]");
      *out = d;
    }
  }
  void integer(const std::string& key, int* out, int lo, int hi) {
    if (const json* v = get(key)) {
      MUGEN_CHECK(v->is_number_integer(), at(key), "expected an integer");
      const long long d = v->get<long long>();
      MUGEN_CHECK(d >= lo && d <= hi, at(key), "value " << d << " outside [" << lo << ", " << hi
                                                         << "]");
      *out = static_cast<int>(d);
    }
  }
  void boolean(const std::string& key, bool* out) {
    if (const json* v = get(key)) {
      MUGEN_CHECK(v->is_boolean(), at(key), "expected true or false");
      *out = v->get<bool>();
    }
  }
  std::optional<std::string> string(const std::string& key) {
    if (const json* v = get(key)) {
      MUGEN_CHECK(v->is_string(), at(key), "expected a string");
      return v->get<std::string>();
    }
    return std::nullopt;
  }

 private:
  const json& j_;
  std::string where_;
  std::set<std::string> seen_;
};

const char* opName(MorphologyStep::Op op) {
  switch (op) {
    case MorphologyStep::Op::kOpen: return "open";
    case MorphologyStep::Op::kClose: return "close";
    case MorphologyStep::Op::kDilate: return "dilate";
    case MorphologyStep::Op::kErode: return "erode";
  }
  return "?";
}

// Applies the keys present in `j` over *p. per_camera_json receives the "cameras" object's
// entries (nullptr inside a camera's own block: overrides do not nest).
void parseSegment(const json& j, const std::string& where, SegmentParams* p,
                  std::map<std::string, json>* per_camera_json) {
  Fields f(j, where);
  if (auto m = f.string("method")) {
    if (*m == "background") p->method = SegmentParams::Method::kBackground;
    else if (*m == "threshold") p->method = SegmentParams::Method::kThreshold;
    else if (*m == "mask") p->method = SegmentParams::Method::kMask;
    else throw Error(f.at("method"), "expected \"background\", \"threshold\" or \"mask\", got \"" + *m + "\"");
    p->method_given = true;
  }
  f.number("chroma_threshold", &p->chroma_threshold, 0, 1);
  f.number("shadow_min", &p->shadow_min, 0, 1);
  f.number("highlight_max", &p->highlight_max, 1, 100);
  f.number("noise_floor", &p->noise_floor, 0, 2);
  f.number("dark_floor", &p->dark_floor, 1e-3, 2);
  f.integer("blur_px", &p->blur_px, 0, 20);
  f.number("threshold", &p->threshold, 0, 1);
  f.integer("min_component_px", &p->min_component_px, 0, 1 << 30);
  f.number("min_component_fraction", &p->min_component_fraction, 0, 1);
  f.integer("fill_holes_px", &p->fill_holes_px, 0, 1 << 30);
  if (const json* m = f.get("morphology")) {
    MUGEN_CHECK(m->is_array(), f.at("morphology"), "expected an array of {\"op\", \"px\"}");
    p->morphology.clear();
    for (size_t i = 0; i < m->size(); ++i) {
      const std::string w = f.at("morphology") + "[" + std::to_string(i) + "]";
      Fields s((*m)[i], w);
      MorphologyStep step;
      const auto op = s.string("op");
      MUGEN_CHECK(op.has_value(), w + ".op", "missing");
      if (*op == "open") step.op = MorphologyStep::Op::kOpen;
      else if (*op == "close") step.op = MorphologyStep::Op::kClose;
      else if (*op == "dilate") step.op = MorphologyStep::Op::kDilate;
      else if (*op == "erode") step.op = MorphologyStep::Op::kErode;
      else throw Error(w + ".op", "expected open, close, dilate or erode, got \"" + *op + "\"");
      s.integer("px", &step.px, 0, 100);
      p->morphology.push_back(step);
    }
  }
  if (const json* cams = f.get("cameras")) {
    MUGEN_CHECK(per_camera_json, f.at("cameras"), "per-camera settings cannot nest");
    MUGEN_CHECK(cams->is_object(), f.at("cameras"), "expected an object keyed by camera name");
    for (auto it = cams->begin(); it != cams->end(); ++it) (*per_camera_json)[it.key()] = *it;
  }
}

json segmentJson(const SegmentParams& p) {
  json morph = json::array();
  for (const auto& s : p.morphology) morph.push_back({{"op", opName(s.op)}, {"px", s.px}});
  const char* method = p.method == SegmentParams::Method::kBackground ? "background"
                       : p.method == SegmentParams::Method::kThreshold ? "threshold"
                                                                        : "mask";
  return {{"method", method},
          {"chroma_threshold", p.chroma_threshold},
          {"shadow_min", p.shadow_min},
          {"highlight_max", p.highlight_max},
          {"noise_floor", p.noise_floor},
          {"dark_floor", p.dark_floor},
          {"blur_px", p.blur_px},
          {"threshold", p.threshold},
          {"morphology", morph},
          {"min_component_px", p.min_component_px},
          {"min_component_fraction", p.min_component_fraction},
          {"fill_holes_px", p.fill_holes_px}};
}

Eigen::Vector3d vec3(const json& j, const std::string& where) {
  MUGEN_CHECK(j.is_array() && j.size() == 3, where, "expected [x, y, z] in metres");
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) {
    MUGEN_CHECK(j[i].is_number(), where, "expected [x, y, z] in metres");
    v[i] = j[i].get<double>();
    MUGEN_CHECK(std::isfinite(v[i]), where, "not finite");
  }
  return v;
}

}  // namespace

const SegmentParams& ReconstructConfig::segmentFor(const std::string& camera) const {
  auto it = camera_segment.find(camera);
  return it == camera_segment.end() ? segment : it->second;
}

ReconstructConfig ReconstructConfig::fromJson(const json& j, const std::string& where) {
  ReconstructConfig c;
  Fields f(j, where);
  if (auto e = f.string("on_error")) {
    if (*e == "fail") c.on_error = OnError::kFail;
    else if (*e == "skip") c.on_error = OnError::kSkip;
    else throw Error(f.at("on_error"), "expected \"fail\" or \"skip\", got \"" + *e + "\"");
  }
  if (const json* s = f.get("segmentation")) {
    std::map<std::string, json> per_camera;
    parseSegment(*s, f.at("segmentation"), &c.segment, &per_camera);
    for (const auto& [name, cj] : per_camera) {
      SegmentParams p = c.segment;  // a camera overrides only what it names
      parseSegment(cj, f.at("segmentation") + ".cameras." + name, &p, nullptr);
      c.camera_segment[name] = p;
    }
  }
  if (const json* s = f.get("carve")) {
    Fields g(*s, f.at("carve"));
    g.number("voxel_size", &c.carve.voxel_size, 1e-5, 10);
    g.integer("min_views", &c.carve.min_views, 1, 64);
    g.integer("coarse_cell", &c.carve.coarse_cell, 1, 4096);
    g.number("margin_px", &c.carve.margin_px, 0, 100);
    if (const json* v = g.get("capture_volume")) {
      Fields b(*v, g.at("capture_volume"));
      const json* lo = b.get("min");
      const json* hi = b.get("max");
      MUGEN_CHECK(lo && hi, g.at("capture_volume"), "needs both \"min\" and \"max\"");
      Eigen::AlignedBox3d box(vec3(*lo, b.at("min")), vec3(*hi, b.at("max")));
      MUGEN_CHECK((box.min().array() < box.max().array()).all(), g.at("capture_volume"),
                  "min must be below max on every axis");
      c.carve.capture_volume = box;
    }
  }
  if (const json* s = f.get("surface")) {
    Fields g(*s, f.at("surface"));
    g.integer("closing_steps", &c.surface.closing_steps, 0, 20);
    g.integer("levelset_smoothing", &c.surface.levelset_smoothing, 0, 100);
    g.number("adaptivity", &c.surface.adaptivity, 0, 1);
    g.number("min_component_fraction", &c.surface.min_component_fraction, 0, 1);
    g.integer("min_component_triangles", &c.surface.min_component_triangles, 0, 1 << 30);
    g.integer("smoothing_iterations", &c.surface.smoothing_iterations, 0, 1000);
    g.number("smoothing_lambda", &c.surface.smoothing_lambda, 0, 1);
    g.number("smoothing_mu", &c.surface.smoothing_mu, -1, 0);
    g.boolean("refine_to_silhouettes", &c.surface.refine_to_silhouettes);
    MUGEN_CHECK(c.surface.smoothing_iterations == 0 ||
                    -c.surface.smoothing_mu > c.surface.smoothing_lambda,
                g.at("smoothing_mu"),
                "Taubin smoothing shrinks the mesh unless |mu| > lambda");
  }
  if (const json* s = f.get("colour")) {
    Fields g(*s, f.at("colour"));
    g.boolean("blend_two", &c.colour.blend_two);
    g.number("min_cos", &c.colour.min_cos, 0, 1);
    g.number("depth_tolerance", &c.colour.depth_tolerance, 0, 100);
    g.number("depth_map_scale", &c.colour.depth_map_scale, 0.05, 1);
    g.number("second_min_ratio", &c.colour.second_min_ratio, 0, 1);
    g.number("rim_px", &c.colour.rim_px, 0, 100);
  }
  if (const json* s = f.get("fusion")) {
    Fields g(*s, f.at("fusion"));
    g.boolean("enabled", &c.fusion.enabled);
    g.number("ambiguous_alpha", &c.fusion.ambiguous_alpha, 0, 1);
    g.number("min_clear_fraction", &c.fusion.min_clear_fraction, 0, 1);
    g.number("min_height", &c.fusion.min_height, -10, 10);
  }
  return c;
}

ReconstructConfig ReconstructConfig::load(const std::string& path) {
  return fromJson(readJsonFile(path), path);
}

json ReconstructConfig::toJson() const {
  json seg = segmentJson(segment);
  if (!camera_segment.empty()) {
    json cams = json::object();
    for (const auto& [name, p] : camera_segment) cams[name] = segmentJson(p);
    seg["cameras"] = cams;
  }
  json carve_j = {{"voxel_size", carve.voxel_size},
                  {"min_views", carve.min_views},
                  {"coarse_cell", carve.coarse_cell},
                  {"margin_px", carve.margin_px}};
  if (carve.capture_volume) {
    const auto& b = *carve.capture_volume;
    carve_j["capture_volume"] = {{"min", {b.min().x(), b.min().y(), b.min().z()}},
                                 {"max", {b.max().x(), b.max().y(), b.max().z()}}};
  }
  return {{"on_error", on_error == OnError::kFail ? "fail" : "skip"},
          {"segmentation", seg},
          {"carve", carve_j},
          {"surface",
           {{"closing_steps", surface.closing_steps},
            {"levelset_smoothing", surface.levelset_smoothing},
            {"adaptivity", surface.adaptivity},
            {"min_component_fraction", surface.min_component_fraction},
            {"min_component_triangles", surface.min_component_triangles},
            {"smoothing_iterations", surface.smoothing_iterations},
            {"smoothing_lambda", surface.smoothing_lambda},
            {"smoothing_mu", surface.smoothing_mu}}},
          {"colour",
           {{"blend_two", colour.blend_two},
            {"min_cos", colour.min_cos},
            {"depth_tolerance", colour.depth_tolerance},
            {"depth_map_scale", colour.depth_map_scale},
            {"second_min_ratio", colour.second_min_ratio},
            {"rim_px", colour.rim_px}}},
          {"fusion",
           {{"enabled", fusion.enabled},
            {"ambiguous_alpha", fusion.ambiguous_alpha},
            {"min_clear_fraction", fusion.min_clear_fraction},
            {"min_height", fusion.min_height}}}};
}

}  // namespace mugen::reconstruct
