#include "core/rig.h"

#include <gtest/gtest.h>

#include <cmath>
#include <unistd.h>

#include <fstream>
#include <functional>
#include <iterator>
#include <sstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <regex>

#include "core/camera_json.h"
#include "core/error.h"
#include "core/fileio.h"
#include "tests/support/test_support.h"
#include "tests/support/cameras.h"

namespace mugen {
namespace {

using test::expectError;
using test::TempDir;

Camera makeCamera(const std::string& name, double angle) {
  Camera c = test::pinholeCamera(name, 1920, 1080, 1400.123456789, 1401.5, 959.75, 541.25);
  c.serial = "SN-" + name;
  c.distortion = {-0.11, 0.031, 0.0004, -0.0002, 0.0012};
  // On a circle of radius 3 m at 1.5 m height, looking at the origin.
  const Eigen::Vector3d centre(3 * std::cos(angle), 3 * std::sin(angle), 1.5);
  const Eigen::Vector3d z = (Eigen::Vector3d(0, 0, 1) - centre).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d world_from_cam_r;
  world_from_cam_r << x, y, z;
  c.cam_from_world.linear() = world_from_cam_r.transpose();
  c.cam_from_world.translation() = -(world_from_cam_r.transpose() * centre);
  return c;
}

Rig makeRig() {
  Rig r;
  r.name = "studio";
  for (int i = 0; i < 4; ++i) r.cameras.push_back(makeCamera("cam0" + std::to_string(i), i * 1.3));
  r.capture_volume = Eigen::AlignedBox3d(Eigen::Vector3d(-1, -1, 0), Eigen::Vector3d(1, 1, 2.2));
  return r;
}

void writeText(const std::string& path, const std::string& text) {
  // A fresh file rather than a truncated one: ext4 flushes a file truncated and rewritten on
  // close (auto_da_alloc), which made the damage sweeps take seconds.
  std::filesystem::remove(path);
  std::ofstream(path, std::ios::binary) << text;
}

void expectSameCamera(const Camera& a, const Camera& b, double tol) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  EXPECT_NEAR(a.fx, b.fx, tol);
  EXPECT_NEAR(a.fy, b.fy, tol);
  EXPECT_NEAR(a.cx, b.cx, tol);
  EXPECT_NEAR(a.cy, b.cy, tol);
  EXPECT_NEAR(a.distortion.k1, b.distortion.k1, tol);
  EXPECT_NEAR(a.distortion.k2, b.distortion.k2, tol);
  EXPECT_NEAR(a.distortion.p1, b.distortion.p1, tol);
  EXPECT_NEAR(a.distortion.p2, b.distortion.p2, tol);
  EXPECT_NEAR(a.distortion.k3, b.distortion.k3, tol);
  EXPECT_LE((a.cam_from_world.matrix() - b.cam_from_world.matrix()).cwiseAbs().maxCoeff(), tol);
}


// Feeds `load` every prefix of `good` (every truncation point) and `flips` single-byte
// corruptions of it. Each must either throw a mugen::Error naming the file, or (a cut that only
// dropped trailing whitespace, a flipped digit) read as a valid result; a truncated file must
// never read as something different from the original. Any other exception type fails.
template <typename Load, typename Same>
void sweepDamage(const std::string& path, const std::string& good, Load load, Same same,
                 int flips = 150) {
  int errors = 0, accepted = 0;
  auto attempt = [&](const std::string& text, bool truncated, const std::string& what) {
    writeText(path, text);
    try {
      const auto result = load();
      ++accepted;
      if (truncated) {
        EXPECT_TRUE(same(result)) << what << " read as valid but different";
      }
    } catch (const Error& e) {
      ++errors;
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << what << ": " << e.what();
    } catch (const std::exception& e) {
      ADD_FAILURE() << what << ": threw a non-mugen exception: " << e.what();
    }
  };
  // Every cut near the ends (headers, closing brackets), about 300 spread over the middle:
  // trying all of them costs seconds on a loaded machine and finds nothing more.
  const size_t step = std::max<size_t>(1, good.size() / 300);
  size_t cuts = 0;
  for (size_t cut = 0; cut < good.size(); ++cut) {
    if (cut > 64 && cut + 64 < good.size() && cut % step) continue;
    ++cuts;
    attempt(good.substr(0, cut), true, "cut at byte " + std::to_string(cut));
  }
  std::mt19937 rng(7);
  const std::string nasty = std::string("\0\xff[]{}.,e-+n: \n9\"<>/", 20);
  for (int i = 0; i < flips; ++i) {
    std::string text = good;
    const size_t at = rng() % text.size();
    text[at] = nasty[rng() % nasty.size()];
    attempt(text, false, "byte " + std::to_string(at) + " set to " + std::to_string(text[at]));
  }
  std::printf("  %s: %zu cuts and %d flips: %d errors, %d accepted\n",
              std::filesystem::path(path).filename().c_str(), cuts, flips, errors,
              accepted);
}

bool sameRig(const Rig& a, const Rig& b) {
  if (a.cameras.size() != b.cameras.size()) return false;
  for (size_t i = 0; i < a.cameras.size(); ++i) {
    const Camera &x = a.cameras[i], &y = b.cameras[i];
    if (x.name != y.name || x.width != y.width || x.height != y.height || x.fx != y.fx ||
        x.fy != y.fy || x.cx != y.cx || x.cy != y.cy || x.distortion.k1 != y.distortion.k1 ||
        x.distortion.k2 != y.distortion.k2 || x.distortion.p1 != y.distortion.p1 ||
        x.distortion.p2 != y.distortion.p2 || x.distortion.k3 != y.distortion.k3 ||
        !x.cam_from_world.isApprox(y.cam_from_world, 1e-12))
      return false;
  }
  return a.capture_volume.has_value() == b.capture_volume.has_value();
}

// ---------------------------------------------------------------------------------- rig.json

TEST(RigJson, SaveLoadRoundTripIsExact) {
  TempDir dir;
  const Rig rig = makeRig();
  rig.save(dir.str("rig.json"));
  EXPECT_FALSE(std::filesystem::exists(dir.str("rig.json") + ".tmp-" + std::to_string(getpid())));
  const Rig back = Rig::load(dir.str("rig.json"));
  EXPECT_EQ(back.name, "studio");
  ASSERT_EQ(back.cameras.size(), 4u);
  for (size_t i = 0; i < 4; ++i) {
    expectSameCamera(back.cameras[i], rig.cameras[i], 0);
    EXPECT_EQ(back.cameras[i].serial, rig.cameras[i].serial);
  }
  ASSERT_TRUE(back.capture_volume);
  EXPECT_EQ(back.capture_volume->max(), rig.capture_volume->max());
  EXPECT_EQ(back.at("cam02").fx, rig.cameras[2].fx);
  EXPECT_EQ(back.find("nope"), nullptr);
  expectError([&] { back.at("nope"); }, {"studio", "nope", "cam00"});
}

TEST(RigJson, OptionalFieldsMayBeOmitted) {
  TempDir dir;
  writeText(dir.str("rig.json"), R"({"cameras": [{"name": "a", "width": 640, "height": 480,
    "fx": 500, "fy": 500, "cx": 320, "cy": 240,
    "cam_from_world": {"rotation": [[1,0,0],[0,1,0],[0,0,1]], "translation": [0,0,2]}}]})");
  const Rig r = Rig::load(dir.str("rig.json"));
  ASSERT_EQ(r.cameras.size(), 1u);
  EXPECT_TRUE(r.cameras[0].distortion.isZero());
  EXPECT_TRUE(r.cameras[0].serial.empty());
  EXPECT_FALSE(r.capture_volume);
  EXPECT_EQ(r.cameras[0].project(Eigen::Vector3d(0, 0, 0)), Eigen::Vector2d(320, 240));
}

// Calibration reports once wrote distortion as the array [k1, k2, p1, p2, k3]; a camera written
// that way reads as the same camera.
TEST(RigJson, DistortionArrayReadsAsTheObject) {
  TempDir dir;
  const Rig rig = makeRig();
  rig.save(dir.str("rig.json"));
  nlohmann::json j = readJsonFile(dir.str("rig.json"));
  const Distortion& d = rig.cameras[1].distortion;
  EXPECT_EQ(j["cameras"][1]["distortion"], distortionToJson(d));
  j["cameras"][1]["distortion"] = {d.k1, d.k2, d.p1, d.p2, d.k3};
  writeText(dir.str("rig.json"), j.dump(1));
  const Rig back = Rig::load(dir.str("rig.json"));
  expectSameCamera(back.cameras[1], rig.cameras[1], 0);
  j["cameras"][1]["distortion"] = {d.k1, d.k2, d.p1, d.p2};
  writeText(dir.str("rig.json"), j.dump(1));
  expectError([&] { Rig::load(dir.str("rig.json")); }, {"cameras[1].distortion", "expected 5 values, got 4"});
}

// Each case edits the saved JSON of makeRig() and names what the message must contain.
TEST(RigJson, CorruptFilesNameFileFieldAndReason) {
  TempDir dir;
  const std::string path = dir.str("rig.json");
  makeRig().save(path);
  const std::string good = readFileText(path);
  const nlohmann::json gj = nlohmann::json::parse(good);

  struct Case {
    const char* what;
    std::function<void(nlohmann::json&)> edit;
    std::vector<std::string> parts;
  };
  const std::vector<Case> cases = {
      {"missing fx", [](auto& j) { j["cameras"][1].erase("fx"); }, {"cameras[1].fx", "missing"}},
      {"missing cameras", [](auto& j) { j.erase("cameras"); }, {"cameras", "missing"}},
      {"wrong type", [](auto& j) { j["cameras"][0]["width"] = "wide"; },
       {"cameras[0].width", "integer"}},
      {"negative width", [](auto& j) { j["cameras"][0]["width"] = -4; },
       {"cameras[0].width", "out of range"}},
      {"zero focal", [](auto& j) { j["cameras"][2]["fy"] = 0; }, {"cam02", "fy", "positive"}},
      {"short translation",
       [](auto& j) { j["cameras"][3]["cam_from_world"]["translation"] = {1, 2}; },
       {"cameras[3].cam_from_world.translation", "expected 3 values, got 2"}},
      {"two rotation rows",
       [](auto& j) { j["cameras"][0]["cam_from_world"]["rotation"].erase(2); },
       {"cameras[0].cam_from_world.rotation", "3 rows"}},
      {"singular rotation",
       [](auto& j) {
         j["cameras"][0]["cam_from_world"]["rotation"] = {{1, 0, 0}, {1, 0, 0}, {0, 0, 1}};
       },
       {"cameras[0].cam_from_world.rotation", "singular"}},
      {"scaled rotation",
       [](auto& j) {
         j["cameras"][1]["cam_from_world"]["rotation"] = {{1.1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
       },
       {"cameras[1].cam_from_world.rotation", "not orthonormal"}},
      {"mirrored rotation",
       [](auto& j) {
         j["cameras"][1]["cam_from_world"]["rotation"] = {{-1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
       },
       {"cameras[1].cam_from_world.rotation", "reflection"}},
      {"null in distortion", [](auto& j) { j["cameras"][0]["distortion"]["k2"] = nullptr; },
       {"cameras[0].distortion.k2", "expected a number, got null"}},
      {"duplicate name", [](auto& j) { j["cameras"][3]["name"] = "cam00"; },
       {"duplicate", "cam00"}},
      {"future version", [](auto& j) { j["version"] = 7; }, {"version", "newer"}},
      {"other format", [](auto& j) { j["format"] = "mugen.take"; }, {"format", "mugen.rig"}},
      {"inverted volume", [](auto& j) { j["capture_volume"]["min"][2] = 5; },
       {"capture_volume", "max must exceed min"}},
      {"no cameras", [](auto& j) { j["cameras"] = nlohmann::json::array(); }, {"no cameras"}},
      {"camera not an object", [](auto& j) { j["cameras"][0] = 3; },
       {"cameras[0]", "expected an object"}},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.what);
    nlohmann::json j = gj;
    c.edit(j);
    writeText(path, j.dump(1));
    expectError([&] { Rig::load(path); }, {path});
    try {
      Rig::load(path);
    } catch (const Error& e) {
      for (const auto& p : c.parts)
        EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
    }
  }

  // Text-level damage: NaN is not JSON, truncation, garbage, an overflowing number.
  std::string nan_text = std::regex_replace(good, std::regex("\"fx\": [0-9.]+"), "\"fx\": NaN", 
                                            std::regex_constants::format_first_only);
  ASSERT_NE(nan_text, good);
  writeText(path, nan_text);
  expectError([&] { Rig::load(path); }, {path, "offset", "invalid JSON"});
  writeText(path, good.substr(0, good.size() / 2));
  expectError([&] { Rig::load(path); }, {path, "offset", "invalid JSON"});
  writeText(path, "\x89PNG\r\n\x1a\n garbage");
  expectError([&] { Rig::load(path); }, {path, "invalid JSON"});
  writeText(path, "");
  expectError([&] { Rig::load(path); }, {path});
  writeText(path, "[1, 2]");
  expectError([&] { Rig::load(path); }, {path, "expected an object"});
  std::string huge = std::regex_replace(good, std::regex("\"cx\": [0-9.]+"), "\"cx\": 1e999",
                                        std::regex_constants::format_first_only);
  writeText(path, huge);
  expectError([&] { Rig::load(path); }, {path, "1e999"});
  expectError([&] { Rig::load(dir.str("absent.json")); }, {"absent.json", "cannot open"});
}

TEST(RigJson, EveryTruncationAndByteFlipIsAnErrorOrHarmless) {
  TempDir dir;
  const std::string path = dir.str("rig.json");
  const Rig rig = makeRig();
  rig.save(path);
  sweepDamage(path, readFileText(path), [&] { return Rig::load(path); },
              [&](const Rig& r) { return sameRig(r, rig); });
}

TEST(RigJson, SaveRefusesAnInvalidRig) {
  TempDir dir;
  Rig r = makeRig();
  r.cameras[1].fx = std::nan("");
  expectError([&] { r.save(dir.str("rig.json")); }, {"rig.json", "cam01", "fx"});
  EXPECT_FALSE(std::filesystem::exists(dir.str("rig.json")));
}

// ------------------------------------------------------------------------------ transformRig

TEST(RigTransform, PixelsAreUnchangedWhenPointsMoveWithTheWorld) {
  const Rig rig = makeRig();
  Eigen::Isometry3d new_from_old = zUpFromUp(Eigen::Vector3d::UnitY());
  new_from_old.translation() = Eigen::Vector3d(0.5, -2, 0.25);
  const Rig moved = transformRig(rig, new_from_old);
  EXPECT_NO_THROW(moved.validate("moved"));
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(0.2, 0.1, 1.0), Eigen::Vector3d(-0.5, 0.3, 0.4)})
    for (size_t i = 0; i < rig.cameras.size(); ++i)
      EXPECT_LT((moved.cameras[i].project(new_from_old * p) - rig.cameras[i].project(p)).norm(),
                1e-9);
  EXPECT_LT((moved.cameras[0].center() - new_from_old * rig.cameras[0].center()).norm(), 1e-12);
  // +Y up -> +Z up: the old box's y extent (-1..1) becomes z, its z extent (0..2.2) becomes -y.
  ASSERT_TRUE(moved.capture_volume);
  EXPECT_NEAR(moved.capture_volume->min().z(), -1 + 0.25, 1e-12);
  EXPECT_NEAR(moved.capture_volume->max().y(), 0 - 2, 1e-12);
  EXPECT_NEAR(moved.capture_volume->min().y(), -2.2 - 2, 1e-12);
  Eigen::Isometry3d shear = Eigen::Isometry3d::Identity();
  shear.linear()(0, 1) = 0.3;
  expectError([&] { transformRig(rig, shear); }, {"not rigid"});
}

TEST(RigTransform, ZUpFromUpTurnsTheGivenAxisToPlusZ) {
  for (const Eigen::Vector3d& up : {Eigen::Vector3d(0, 1, 0), Eigen::Vector3d(0, 0, -1),
                                   Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(-1, 0, 0),
                                   Eigen::Vector3d(0.3, 2, 0.1)}) {
    const Eigen::Isometry3d t = zUpFromUp(up);
    EXPECT_LT((t.linear() * up.normalized() - Eigen::Vector3d::UnitZ()).norm(), 1e-12) << up;
    EXPECT_NEAR(t.linear().determinant(), 1, 1e-12);
  }
  // glTF convention: +Y up, so (x, y, z) -> (x, -z, y).
  const Eigen::Isometry3d g = zUpFromUp(Eigen::Vector3d::UnitY());
  EXPECT_LT((g * Eigen::Vector3d(1, 2, 3) - Eigen::Vector3d(1, -3, 2)).norm(), 1e-12);
  expectError([] { zUpFromUp(Eigen::Vector3d::Zero()); }, {"up vector"});
}

// ------------------------------------------------------------------------- Middlebury par.txt

TEST(MiddleburyPar, DinoConventionsMatchThePhotographs) {
  MUGEN_REQUIRE_SHARED(dir, "middlebury/dinoSparseRing");
  const Rig rig = importMiddleburyPar(dir + "/dinoSR_par.txt", 640, 480);
  ASSERT_EQ(rig.cameras.size(), 16u);
  EXPECT_EQ(rig.name, "dinoSR");
  EXPECT_EQ(rig.cameras[0].name, "dinoSR0001");
  EXPECT_DOUBLE_EQ(rig.cameras[0].fx, 3310.4);
  EXPECT_DOUBLE_EQ(rig.cameras[0].cy, 200.55);

  // The tight bounding box from the folder's README.txt.
  const Eigen::AlignedBox3d box(Eigen::Vector3d(-0.061897, -0.018874, -0.057845),
                                Eigen::Vector3d(0.010897, 0.068227, 0.015495));
  const double threshold = 0.19 * 255;  // README's silhouette threshold
  int on_dino = 0;
  double worst_outside = 0;
  for (const Camera& cam : rig.cameras) {
    const cv::Mat img = cv::imread(dir + "/" + cam.name + ".png", cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(img.empty()) << cam.name;
    ASSERT_EQ(img.cols, cam.width);
    ASSERT_EQ(img.rows, cam.height);
    Eigen::Vector2d c;
    ASSERT_TRUE(cam.project(box.center(), &c)) << cam.name << ": centre behind the camera";
    bool bright = false;
    for (int dy = -5; dy <= 5 && !bright; ++dy)
      for (int dx = -5; dx <= 5 && !bright; ++dx) {
        if (dx * dx + dy * dy > 25) continue;
        const int x = static_cast<int>(std::lround(c.x())) + dx;
        const int y = static_cast<int>(std::lround(c.y())) + dy;
        if (x >= 0 && y >= 0 && x < img.cols && y < img.rows && img.at<uint8_t>(y, x) > threshold)
          bright = true;
      }
    on_dino += bright;
    for (int i = 0; i < 8; ++i) {
      Eigen::Vector2d px;
      ASSERT_TRUE(
          cam.project(box.corner(static_cast<Eigen::AlignedBox3d::CornerType>(i)), &px));
      const double out = std::max({-px.x(), -px.y(), px.x() - cam.width, px.y() - cam.height, 0.0});
      worst_outside = std::max(worst_outside, out);
      EXPECT_TRUE(cam.inImage(px, 100)) << cam.name << " corner " << i << " at " << px.transpose();
    }
  }
  std::printf("  box centre on the dinosaur in %d of 16 views; corners at most %.1f px outside\n",
              on_dino, worst_outside);
  EXPECT_GE(on_dino, 15);
}

TEST(MiddleburyPar, CorruptFilesNameLineFieldAndReason) {
  TempDir dir;
  const std::string path = dir.str("x_par.txt");
  const std::string line1 =
      "a.png 500 0 320 0 500 240 0 0 1 1 0 0 0 1 0 0 0 1 0.1 0.2 2.0";
  const std::string line2 =
      "b.png 500 0 320 0 500 240 0 0 1 0 1 0 -1 0 0 0 0 1 0.1 0.2 2.0";
  writeText(path, "2\n" + line1 + "\n\n" + line2 + "\n");
  const Rig ok = importMiddleburyPar(path, 640, 480);
  ASSERT_EQ(ok.cameras.size(), 2u);
  EXPECT_EQ(ok.name, "x");
  EXPECT_EQ(ok.cameras[1].name, "b");
  EXPECT_EQ(ok.cameras[1].project(Eigen::Vector3d(0.2, -0.1, 0)), Eigen::Vector2d(320, 240));

  auto bad = [&](const std::string& text, std::initializer_list<std::string> parts) {
    SCOPED_TRACE(text.substr(0, 60));
    writeText(path, text);
    expectError([&] { importMiddleburyPar(path, 640, 480); }, parts);
  };
  auto swap = [&](int token, const std::string& value) {
    std::istringstream is(line2);
    std::vector<std::string> t{std::istream_iterator<std::string>(is), {}};
    t[token] = value;
    std::string s;
    for (const auto& x : t) s += x + " ";
    return s;
  };
  bad("", {path, "empty file"});
  bad("sixteen\n" + line1, {path + ":1", "image count", "sixteen"});
  bad("3\n" + line1 + "\n" + line2 + "\n", {path, "truncated", "promises 3", "only 2"});
  bad("2\n" + line1 + "\n" + line2.substr(0, 30) + "\n", {path + ":3", "expected 22 fields"});
  bad("2\n" + line1 + "\n" + swap(5, "nan") + "\n", {path + ":3", "k22", "finite"});
  bad("2\n" + line1 + "\n" + swap(20, "0.2x") + "\n", {path + ":3", "t2", "expected a number"});
  bad("2\n" + line1 + "\n" + swap(11, "0") + "\n", {path + ":3", "R", "singular"});
  bad("2\n" + line1 + "\n" + swap(11, "1.01") + "\n", {path + ":3", "R", "not orthonormal"});
  bad("2\n" + line1 + "\n" + swap(18, "-1") + "\n", {path + ":3", "R", "reflection"});
  bad("2\n" + line1 + "\n" + swap(2, "3") + "\n", {path + ":3", "k12", "skew"});
  bad("2\n" + line1 + "\n" + swap(1, "-500") + "\n", {path + ":3", "focal"});
  bad("2\n" + line1 + "\n" + swap(7, "0.5") + "\n", {path + ":3", "K", "upper-triangular"});
  bad("1\n" + line1 + "\n" + line2 + "\n", {path + ":3", "more image lines"});
  bad("2\n" + line1 + "\n" + swap(0, "a.png") + "\n", {path + ":3", "duplicate"});
  bad("\x89PNG\r\n\x1a\n\x01\x02", {path, "image count"});
  expectError([&] { importMiddleburyPar(dir.str("absent_par.txt"), 640, 480); },
              {"absent_par.txt", "cannot open"});
  expectError([&] { importMiddleburyPar(path, 0, 480); }, {"image size"});
}

TEST(MiddleburyPar, EveryTruncationAndByteFlipIsAnErrorOrHarmless) {
  TempDir dir;
  const std::string path = dir.str("x_par.txt");
  const std::string good =
      "2\na.png 500 0 320 0 500 240 0 0 1 1 0 0 0 1 0 0 0 1 0.1 0.2 2.0\n"
      "b.png 500 0 320 0 500 240 0 0 1 0 1 0 -1 0 0 0 0 1 0.1 0.2 2.0\n";
  writeText(path, good);
  const Rig rig = importMiddleburyPar(path, 640, 480);
  sweepDamage(path, good, [&] { return importMiddleburyPar(path, 640, 480); },
              [&](const Rig& r) { return sameRig(r, rig); });
}

// ---------------------------------------------------------------------- OpenCV FileStorage

TEST(OpenCvCalibration, ExportImportRoundTripXmlAndYaml) {
  TempDir dir;
  const Camera cam = makeCamera("cam07", 0.7);
  for (const char* ext : {".xml", ".yml", ".yaml"}) {
    SCOPED_TRACE(ext);
    const std::string path = dir.str(std::string("cam07") + ext);
    exportOpenCvCamera(cam, path, 0.001);  // millimetres
    const std::string text = readFileText(path);
    EXPECT_NE(text.find("camera_matrix"), std::string::npos);
    const Camera back = importOpenCvCamera(path, "cam07", 0.001);
    expectSameCamera(back, cam, 1e-9);
  }
  expectError([&] { exportOpenCvCamera(cam, dir.str("cam.txt"), 1); }, {"cam.txt", "extension"});
}

// A file as OpenCV's calibration sample and stereo tools write it, with other key names,
// a 3x3 rotation matrix and a translation in millimetres.
constexpr const char* kToolYaml = R"(%YAML:1.0
---
ImageWidth: 1280
ImageHeight: 720
K: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 900., 0., 640.5, 0., 901., 360.25, 0., 0., 1. ]
D: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ -0.2, 0.05, 0.001, 0.0005, 0. ]
R: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 0., -1., 0., 1., 0., 0., 0., 0., 1. ]
T: [ 100., -50., 2500. ]
)";

TEST(OpenCvCalibration, EveryTruncationAndByteFlipIsAnErrorOrHarmless) {
  TempDir dir;
  const Camera cam = makeCamera("cam07", 0.7);
  for (const char* name : {"cam.xml", "cam.yml"}) {
    const std::string path = dir.str(name);
    exportOpenCvCamera(cam, path, 0.001);
    Rig one;
    one.cameras = {importOpenCvCamera(path, "cam07", 0.001)};
    sweepDamage(path, readFileText(path),
                [&] {
                  Rig r;
                  r.cameras = {importOpenCvCamera(path, "cam07", 0.001)};
                  return r;
                },
                [&](const Rig& r) { return sameRig(r, one); });
  }
}

TEST(OpenCvCalibration, ReadsAliasesMatrixRotationAndUnits) {
  TempDir dir;
  const std::string path = dir.str("left.yml");
  writeText(path, kToolYaml);
  const Camera c = importOpenCvCamera(path, "left", 0.001);
  EXPECT_EQ(c.width, 1280);
  EXPECT_EQ(c.height, 720);
  EXPECT_EQ(c.fx, 900);
  EXPECT_EQ(c.cy, 360.25);
  EXPECT_EQ(c.distortion.k1, -0.2);
  EXPECT_EQ(c.cam_from_world.linear()(0, 1), -1);
  EXPECT_LT((c.cam_from_world.translation() - Eigen::Vector3d(0.1, -0.05, 2.5)).norm(), 1e-12);
  // The world origin lies on the optical axis offset by t: check the pixel.
  EXPECT_LT((c.project(Eigen::Vector3d(0, 0, 0)) - c.project(c.world_from_cam() *
                                                            Eigen::Vector3d(0.1, -0.05, 2.5)))
                .norm(),
            1e-9);
}

TEST(OpenCvCalibration, CorruptFilesNameFileKeyAndReason) {
  TempDir dir;
  const std::string good = kToolYaml;
  auto bad = [&](const std::string& name, const std::string& text,
                 std::initializer_list<std::string> parts, int fw = 0, int fh = 0) {
    SCOPED_TRACE(name);
    const std::string path = dir.str(name);
    writeText(path, text);
    std::vector<std::string> all(parts);
    all.push_back(path);
    try {
      importOpenCvCamera(path, "cam", 0.001, {}, fw, fh);
      ADD_FAILURE() << "no error for " << name;
    } catch (const Error& e) {
      if (std::getenv("MUGEN_SHOW_ERRORS")) std::printf("  %s\n", e.what());
      for (const auto& p : all)
        EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
    }
  };
  auto replace = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    const size_t at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return s.replace(at, from.size(), to);
  };
  bad("empty.yml", "", {"empty file"});
  bad("garbage.yml", "\x89PNG\r\n\x1a\n\x01\x02\x03 not yaml {[", {"OpenCV FileStorage"});
  bad("indent.yml", "%YAML:1.0\n---\nK: [1, 2\nD: 5\n", {":4", "malformed", "indentation"});
  bad("truncated.yml", good.substr(0, good.find("D: !!")) + "D: !!opencv-matrix\n   rows: 1\n",
      {"key D", "not a complete opencv-matrix"});
  bad("cut.yml", good.substr(0, good.size() / 2), {});
  bad("nan.yml", replace("900.,", ".nan,"), {"key K", "(0,0)", "not a finite"});
  bad("singular.yml", replace("0., -1., 0., 1., 0., 0.", "0., -1., 0., 0., -1., 0."),
      {"key R", "singular"});
  bad("nonortho.yml", replace("0., -1., 0., 1., 0., 0.", "0., -1.2, 0., 1., 0., 0."),
      {"key R", "not orthonormal"});
  bad("count.yml", replace("data: [ -0.2, 0.05, 0.001, 0.0005, 0. ]", "data: [ -0.2, 0.05 ]"),
      {"key D", "rows*cols"});
  bad("k2x2.yml",
      replace("rows: 3\n   cols: 3\n   dt: d\n   data: [ 900., 0., 640.5, 0., 901., 360.25, 0., "
              "0., 1. ]",
              "rows: 2\n   cols: 2\n   dt: d\n   data: [ 900., 0., 0., 901. ]"),
      {"key K", "expected 3x3"});
  bad("t2.yml", replace("T: [ 100., -50., 2500. ]", "T: [ 100., -50. ]"),
      {"key T", "expected 3 values"});
  bad("tstring.yml", replace("T: [ 100., -50., 2500. ]", "T: \"far away\""), {"key T", "matrix"});
  bad("nok.yml", replace("K: !!", "Kamera: !!"), {"missing camera matrix", "camera_matrix"});
  bad("not.yml", replace("T: [ 100., -50., 2500. ]", ""), {"missing translation", "tvec"});
  bad("nosize.yml", replace("ImageWidth: 1280\n", ""), {"missing image width", "image_width"});
  bad("badsize.yml", replace("ImageWidth: 1280", "ImageWidth: -3"), {"ImageWidth", "positive"});
  bad("xml-truncated.xml",
      "<?xml version=\"1.0\"?>\n<opencv_storage>\n<camera_matrix type_id=\"opencv-matrix\">\n"
      "<rows>3</rows><cols>3</cols><dt>d</dt><data>1 0 0 0 1",
      {"truncated XML", "</opencv_storage>"});
  bad("xml-mismatched.xml",
      "<?xml version=\"1.0\"?>\n<opencv_storage>\n<K>1 2\n</D>\n</opencv_storage>\n",
      {"xml-mismatched.xml:4", "malformed"});
  bad("nul.yml", replace("ImageHeight", std::string("Image\0eight", 12)), {"offset 36", "NUL byte"});
  // With a fallback size a sizeless file reads.
  const std::string path = dir.str("sizeless.yml");
  writeText(path, replace("ImageWidth: 1280\nImageHeight: 720\n", ""));
  EXPECT_EQ(importOpenCvCamera(path, "cam", 1, {}, 640, 480).width, 640);
  expectError([&] { importOpenCvCamera(dir.str("absent.xml"), "cam", 1); },
              {"absent.xml", "cannot open"});
  expectError([&] { importOpenCvCamera(path, "cam", 0); }, {"metres_per_unit"});
}

}  // namespace
}  // namespace mugen
