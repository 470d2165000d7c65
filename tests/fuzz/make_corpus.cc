// Writes the harnesses' seed corpora, corpus/<name>/, with the project's own writers (takes,
// clips, graphs, rigs, PLY, OpenCV calibrations, HID reports, input recordings), the example
// configs in config/, and small hand-made files where the project only reads a format
// (Middlebury par.txt, glTF). Run: make_corpus SOURCE_DIR OUT_DIR.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "core/clip.h"
#include "core/fileio.h"
#include "core/graph.h"
#include "core/mesh.h"
#include "core/rig.h"
#include "runtime/input/glove/glove.h"
#include "runtime/input/hydra/hydra.h"
#include "runtime/input/pen/pen.h"
#include "runtime/input/replay.h"
#include "runtime/input/spacemouse/spacemouse.h"
#include "tests/core/core_fixtures.h"
#include "tests/fuzz/take_fuzz_base.h"

namespace fs = std::filesystem;
using namespace mugen;
using nlohmann::json;

namespace {

std::string g_out;

std::string seed(const std::string& harness, const std::string& name) {
  fs::create_directories(g_out + "/" + harness);
  return g_out + "/" + harness + "/" + name;
}
void seedBytes(const std::string& harness, const std::string& name, const std::string& bytes) {
  writeFileAtomic(seed(harness, name), bytes);
}
void seedBytes(const std::string& harness, const std::string& name, const std::vector<uint8_t>& b) {
  seedBytes(harness, name, std::string(b.begin(), b.end()));
}

Rig sampleRig() {
  Rig rig = fuzz::smallRig();
  rig.cameras[1].distortion.k1 = -0.12;
  rig.cameras[1].distortion.p2 = 0.001;
  rig.capture_volume = Eigen::AlignedBox3d(Eigen::Vector3d(-1, -1, 0), Eigen::Vector3d(1, 1, 2));
  return rig;
}

void rigs(const std::string& src) {
  sampleRig().save(seed("rig_json", "small.json"));
  Rig::load(src + "/config/rig-studio4.json").save(seed("rig_json", "studio4.json"));
  // Middlebury par.txt: count, then name K(9) R(9) t(3) per image (the format's own layout).
  std::string par = "2\n";
  for (int i = 0; i < 2; ++i)
    par += "dino000" + std::to_string(i) + ".png 3310.4 0 316.73 0 3325.5 200.55 0 0 1 "
           "0.0597 -0.9979 0.0218 -0.0186 -0.0229 -0.9996 0.9980 0.0593 -0.0200 "
           "-0.0543 0.0040 0.6" + std::to_string(i) + "\n";
  seedBytes("middlebury_par", "two.txt", par);
  exportOpenCvCamera(sampleRig().cameras[1], seed("opencv_calibration", "cam.yml"), 0.001);
  exportOpenCvCamera(sampleRig().cameras[0], seed("opencv_calibration", "cam.xml"), 1);
}

void meshes() {
  const Mesh m = test::makeColouredCube();
  writePly(seed("ply", "cube_binary.ply"), m, PlyFormat::kBinaryLittleEndian);
  writePly(seed("ply", "cube_ascii.ply"), m, PlyFormat::kAscii);
  writePly(seed("ply", "octahedron.ply"), test::makeOctahedron(), PlyFormat::kAscii);
  ClipWriter w(seed("clip", "two.clip"), "two", 30);
  for (int i = 0; i < 2; ++i) {
    ClipFrame f;
    f.mesh = i ? test::makeColouredCube() : test::makeOctahedron();
    f.skeleton = test::makeSkeletonY();
    f.volume = {1, 2, 3, 4};
    f.timestamp = i / 30.0;
    f.source_frame = static_cast<uint32_t>(i);
    w.append(f);
  }
  w.finish();
  MotionGraph g;
  g.clips = {{"walk", "clips/walk.clip", 4, 30}, {"wave", "clips/wave.clip", 3, 29.97}};
  Transition t;
  t.from_clip = 0, t.from_frame = 1, t.to_clip = 1, t.to_frame = 0, t.cost = 0.03, t.yaw = 0.5;
  t.clip_file = "transitions/walk_1_wave_0.clip";
  t.length = 8;
  Transition cut;
  cut.from_clip = 1, cut.from_frame = 2, cut.to_clip = 0, cut.to_frame = 2;
  Transition loop;
  loop.from_clip = 0, loop.from_frame = 3, loop.to_clip = 0, loop.to_frame = 0, loop.cost = 0.01;
  loop.clip_file = "transitions/walk_3_walk_0.clip";
  loop.length = 5;
  g.transitions = {loop, t, cut};
  g.loops = {{0, 0}};
  g.wait = {{{0, 8}, {0, 11}, {0, 14}, {0, 11}}, {{2, 0}, {1, 0}, {0, 0}}};
  g.save(seed("graph_json", "two_clips.json"));
}

void configs(const std::string& src) {
  for (const auto& e : fs::directory_iterator(src + "/config")) {
    const std::string n = e.path().filename().string();
    if (n.rfind("runtime", 0) == 0) fs::copy_file(e.path(), seed("runtime_config", n), fs::copy_options::overwrite_existing);
    if (n.rfind("reconstruct", 0) == 0)
      fs::copy_file(e.path(), seed("reconstruct_config", n), fs::copy_options::overwrite_existing);
    if (n.rfind("studio", 0) == 0) fs::copy_file(e.path(), seed("studio_config", n), fs::copy_options::overwrite_existing);
  }
  const char* requests[] = {R"({"cmd": "cameras"})", R"({"cmd": "status"})", R"({"cmd": "background", "frames": 5})",
                            R"({"cmd": "start", "take": "t-1_a.b"})", R"({"cmd": "stop", "take": "t"})",
                            "{\"cmd\": \"\xA1\"}"};
  int i = 0;
  for (const char* r : requests) seedBytes("daemon_request", "req" + std::to_string(i++), std::string(r));
}

void input() {
  using namespace runtime::input;
  hydra::Report h;
  h.sequence = 7;
  h.controllers[0].position_mm = {100, -50, 300};
  h.controllers[1].orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitY()));
  h.controllers[1].buttons = 0x21;
  h.controllers[1].trigger = 0.5;
  pen::Report p;
  p.tip = p.in_range = true;
  std::vector<std::pair<DeviceKind, std::vector<uint8_t>>> reports = {
      {DeviceKind::kHydra, hydra::encode(h)},
      {DeviceKind::kSpaceMouse, spacemouse::encodeAxes(1, {100, -200, 300})},
      {DeviceKind::kSpaceMouse, spacemouse::encodeAxes(2, {-5, 0, 350})},
      {DeviceKind::kPen, pen::encode(p)},
      {DeviceKind::kGlove, glove::encode({100, 2000, 30000, 65535, 0})}};
  int i = 0;
  for (const auto& [kind, bytes] : reports) {
    const std::string dev = deviceKindName(kind);
    seedBytes(dev + "_report", "r" + std::to_string(i++), bytes);
    Recording rec;
    rec.device = kind;
    for (int k = 0; k < 3; ++k) rec.reports.push_back({k * 0.01, bytes});
    writeRecording(seed("replay", dev + std::to_string(i) + ".jsonl"), rec);
  }
}

// A glTF 2.0 asset by the format's own rules: one triangle, one node it hangs on, and an
// animation of that node's translation; as .gltf (base64 buffer) and as .glb.
void gltf() {
  std::vector<float> floats = {0, 0, 0, 1, 0, 0, 0, 1, 0,  // positions (3 vertices)
                               0, 1,                       // animation key times
                               0, 0, 0, 0, 0, 0.5f};       // translations
  std::string bin(reinterpret_cast<const char*>(floats.data()), floats.size() * 4);
  json doc = {{"asset", {{"version", "2.0"}}},
              {"scene", 0},
              {"scenes", {{{"nodes", {0}}}}},
              {"nodes", {{{"mesh", 0}, {"name", "body"}}}},
              {"meshes", {{{"primitives", {{{"attributes", {{"POSITION", 0}}}}}}}}},
              {"buffers", {{{"byteLength", bin.size()}}}},
              {"bufferViews", {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", 36}},
                               {{"buffer", 0}, {"byteOffset", 36}, {"byteLength", 8}},
                               {{"buffer", 0}, {"byteOffset", 44}, {"byteLength", 24}}}},
              {"accessors", {{{"bufferView", 0}, {"componentType", 5126}, {"count", 3}, {"type", "VEC3"},
                              {"min", {0, 0, 0}}, {"max", {1, 1, 0}}},
                             {{"bufferView", 1}, {"componentType", 5126}, {"count", 2}, {"type", "SCALAR"},
                              {"min", {0}}, {"max", {1}}},
                             {{"bufferView", 2}, {"componentType", 5126}, {"count", 2}, {"type", "VEC3"}}}},
              {"animations", {{{"name", "rise"},
                               {"samplers", {{{"input", 1}, {"output", 2}, {"interpolation", "LINEAR"}}}},
                               {"channels", {{{"sampler", 0}, {"target", {{"node", 0}, {"path", "translation"}}}}}}}}}};
  // .glb: 12-byte header, a JSON chunk padded with spaces, a BIN chunk padded with zeros.
  std::string js = doc.dump();
  while (js.size() % 4) js += ' ';
  while (bin.size() % 4) bin += '\0';
  auto u32 = [](uint32_t v) { return std::string(reinterpret_cast<const char*>(&v), 4); };
  const std::string glb = "glTF" + u32(2) + u32(static_cast<uint32_t>(12 + 8 + js.size() + 8 + bin.size())) +
                          u32(static_cast<uint32_t>(js.size())) + "JSON" + js +
                          u32(static_cast<uint32_t>(bin.size())) + std::string("BIN\0", 4) + bin;
  seedBytes("gltf_actor", "triangle.glb", glb);
  static const char* b64 = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string enc;
  for (size_t i = 0; i < bin.size(); i += 3) {
    const uint32_t v = (uint8_t(bin[i]) << 16) | (i + 1 < bin.size() ? uint8_t(bin[i + 1]) << 8 : 0) |
                       (i + 2 < bin.size() ? uint8_t(bin[i + 2]) : 0);
    enc += b64[v >> 18];
    enc += b64[(v >> 12) & 63];
    enc += i + 1 < bin.size() ? b64[(v >> 6) & 63] : '=';
    enc += i + 2 < bin.size() ? b64[v & 63] : '=';
  }
  doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + enc;
  seedBytes("gltf_actor", "triangle.gltf", doc.dump(1));
}

void takes() {
  const auto& files = fuzz::baseTake();
  seedBytes("take_json", "take.json", files.at("take.json"));
  seedBytes("take_frames", "cam1.frames", files.at("frames/cam1.frames"));
  seedBytes("take_recover", "cam1.frames", files.at("frames/cam1.frames"));
  seedBytes("take_wal", "index.wal", files.at("frames/index.wal"));
  // A take whose recorder was killed: its index and frames as they were at the kill.
  const std::string dir = fuzz::path("killed");
  fs::remove_all(dir);
  fuzz::writeSmallTake(dir, /*finish=*/false);
  seedBytes("take_wal", "index_unfinished.wal", readFileText(dir + "/frames/index.wal"));
  seedBytes("take_recover", "cam1_unfinished.frames", readFileText(dir + "/frames/cam1.frames"));
  fs::remove_all(dir);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: make_corpus SOURCE_DIR OUT_DIR\n");
    return 2;
  }
  g_out = argv[2];
  try {
    rigs(argv[1]);
    meshes();
    configs(argv[1]);
    input();
    gltf();
    takes();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "make_corpus: error: %s\n", e.what());
    return 1;
  }
  fs::remove_all(fuzz::workDir());
  return 0;
}
