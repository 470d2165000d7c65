// `mugen-capture import`: a virtual-studio take exported as one lossless FFV1 video per camera
// with its rig written as OpenCV FileStorage files (millimetres, world z pointing down) comes
// back as the same take; each bad input names the camera and the file.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <nlohmann/json.hpp>
#include <algorithm>

#include "capture/import/import.h"
#include "capture/studio/sim_record.h"
#include "core/error.h"
#include "core/rig.h"
#include "core/take.h"
#include "core/take_masks.h"
#include "tests/support/test_support.h"

namespace mugen::importer {
namespace {

namespace fs = std::filesystem;

constexpr uint32_t kFrames = 6;

void writePng(const Image& img, const std::string& path) {
  cv::Mat rgb(img.height, img.width, CV_8UC3, const_cast<uint8_t*>(img.data.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  ASSERT_TRUE(cv::imwrite(path, bgr)) << path;
}

// One recorded take, its videos and calibration files, shared by the tests of this file.
struct Footage {
  test::TempDir dir;
  std::string take;
  std::vector<std::string> names;
  Rig file_rig;  // the rig in the files' world: millimetres, z pointing down

  Footage() {
    take = dir.str("sim");
    studio::SimRecordOptions o;
    o.motion = "idle";
    o.frames = kFrames;
    o.rig_path = test::sourceDir() + "/config/rig-studio4.json";
    o.out_dir = take;
    o.masks = false;
    o.progress = false;
    studio::recordSimTake(o);
    TakeReader r(take);
    // The file's world has z pointing down: file_from_mugen turns 180 degrees about x.
    file_rig = transformRig(r.rig(), zUpFromUp(-Eigen::Vector3d::UnitZ()).inverse());
    for (size_t c = 0; c < r.cameraCount(); ++c) {
      const std::string name = r.info().cameras[c].name;
      names.push_back(name);
      const fs::path png = dir.path() / ("png_" + name);
      fs::create_directories(png);
      for (uint32_t f = 0; f < kFrames; ++f) {
        char buf[32];
        std::snprintf(buf, sizeof buf, "/%06u.png", f);
        writePng(*r.readImage(f, c), png.string() + buf);
      }
      writePng(*r.background(c), dir.str(name + "_bg.png"));
      const std::string cmd = "ffmpeg -loglevel error -y -framerate 30 -i " + png.string() +
                              "/%06d.png -c:v ffv1 -pix_fmt bgr0 " + video(name);
      EXPECT_EQ(test::runCommand(cmd), 0) << cmd;
      exportOpenCvCamera(file_rig.cameras[c], calibration(name), 0.001);
    }
  }
  std::string video(const std::string& n) const { return dir.str(n + ".mkv"); }
  std::string sequence(const std::string& n) const { return dir.str("png_" + n) + "/%06d.png"; }
  std::string calibration(const std::string& n) const { return dir.str(n + ".yml"); }

  ImportOptions options(const std::string& out) const {
    ImportOptions o;
    for (const auto& n : names)
      o.cameras.push_back({n, video(n), dir.str(n + "_bg.png"), calibration(n), "", ""});
    o.metres_per_unit = 0.001;
    o.world_up = "-z";
    o.out_dir = dir.str(out);
    o.progress = false;
    return o;
  }
};

Footage& footage() {
  static Footage f;
  return f;
}

TEST(ImportIntegration, StudioTakeRoundTripsThroughFfv1AndOpenCvFiles) {
  const Footage& f = footage();
  const ImportOptions o = f.options("imported");
  const nlohmann::json report = importFootage(o);
  EXPECT_EQ(report["frame_count"], kFrames);
  const TakeReader orig(f.take), imp(o.out_dir);
  EXPECT_EQ(imp.info().source, "import");
  ASSERT_EQ(imp.frameCount(), kFrames);
  ASSERT_EQ(imp.cameraCount(), orig.cameraCount());
  double worst_rel = 0;
  for (size_t c = 0; c < orig.cameraCount(); ++c) {
    const Camera& a = orig.rig().cameras[c];
    const Camera& b = imp.rig().at(a.name);
    EXPECT_EQ(a.width, b.width);
    EXPECT_EQ(a.height, b.height);
    auto rel = [&](double x, double y) {
      worst_rel = std::max(worst_rel, std::abs(x - y) / std::max(1.0, std::abs(x)));
    };
    rel(a.fx, b.fx), rel(a.fy, b.fy), rel(a.cx, b.cx), rel(a.cy, b.cy);
    rel(a.distortion.k1, b.distortion.k1), rel(a.distortion.k2, b.distortion.k2);
    rel(a.distortion.p1, b.distortion.p1), rel(a.distortion.p2, b.distortion.p2);
    rel(a.distortion.k3, b.distortion.k3);
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) rel(a.cam_from_world.linear()(i, j), b.cam_from_world.linear()(i, j));
      rel(a.cam_from_world.translation()(i), b.cam_from_world.translation()(i));
      rel(a.center()(i), b.center()(i));
    }
    // FFV1 is lossless: every pixel of every frame and the plate come back exactly.
    for (uint32_t fr = 0; fr < kFrames; ++fr) {
      const Image x = *orig.readImage(fr, c), y = *imp.readImage(fr, c);
      ASSERT_EQ(x.format, y.format);
      EXPECT_TRUE(x.data == y.data) << a.name << " frame " << fr;
    }
    EXPECT_TRUE(orig.background(c)->data == imp.background(c)->data) << a.name;
  }
  std::printf("rig worst relative error %.3g\n", worst_rel);
  EXPECT_LE(worst_rel, 1e-6);
}

TEST(ImportIntegration, FramesCutsEveryCameraAndBackgroundVideoGivesMedian) {
  const Footage& f = footage();
  ImportOptions o = f.options("cut");
  o.frames = std::make_pair(2u, 5u);
  // The camera's own video as its background: the plate is each pixel's median over 6 frames.
  o.cameras[0].background = f.video(f.names[0]);
  importFootage(o);
  const TakeReader orig(f.take), imp(o.out_dir);
  ASSERT_EQ(imp.frameCount(), 3u);
  for (uint32_t fr = 0; fr < 3; ++fr)
    for (size_t c = 0; c < imp.cameraCount(); ++c)
      EXPECT_TRUE(orig.readImage(fr + 2, c)->data == imp.readImage(fr, c)->data);
  const Image plate = *imp.background(0);
  std::vector<Image> frames;
  for (uint32_t fr = 0; fr < kFrames; ++fr) frames.push_back(*orig.readImage(fr, 0));
  for (size_t i = 0; i < plate.data.size(); i += 997) {
    std::vector<uint8_t> v;
    for (const auto& im : frames) v.push_back(im.data[i]);
    std::sort(v.begin(), v.end());
    ASSERT_EQ(plate.data[i], v[2]) << "byte " << i;
  }
}

void expectError(const ImportOptions& o, const std::string& camera, const std::string& file,
                 const std::string& why) {
  try {
    importFootage(o);
    ADD_FAILURE() << "no error; expected " << why;
  } catch (const Error& e) {
    const std::string msg = e.where() + ": " + e.why();
    EXPECT_NE(msg.find("camera " + camera), std::string::npos) << msg;
    EXPECT_NE(msg.find(file), std::string::npos) << msg;
    EXPECT_NE(msg.find(why), std::string::npos) << msg;
  }
  EXPECT_FALSE(fs::exists(fs::path(o.out_dir) / "take.json")) << o.out_dir;
}

TEST(ImportIntegration, BadInputsNameTheCameraAndFile) {
  const Footage& f = footage();
  const std::string n1 = f.names[1];
  {  // a video that does not open
    ImportOptions o = f.options("bad1");
    const std::string junk = f.dir.str("junk.mkv");
    std::ofstream(junk) << "this is not a video";
    o.cameras[1].video = junk;
    expectError(o, n1, junk, "cannot open video");
  }
  {  // a video that opens but whose stream cannot be decoded: a header, then garbage
    ImportOptions o = f.options("bad2");
    const std::string cut = f.dir.str("cut.mkv");
    std::ifstream in(f.video(n1), std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), {});
    for (size_t i = 2000; i < bytes.size(); ++i) bytes[i] = static_cast<char>(i * 7);
    std::ofstream(cut, std::ios::binary) << bytes;
    o.cameras[1].video = cut;
    try {
      importFootage(o);
      ADD_FAILURE() << "a corrupted video imported";
    } catch (const Error& e) {
      EXPECT_NE(e.where().find("camera " + n1), std::string::npos) << e.where();
      EXPECT_NE(e.where().find(cut), std::string::npos) << e.where();
    }
  }
  {  // different lengths
    ImportOptions o = f.options("bad3");
    const std::string shorter = f.dir.str("short.mkv");
    ASSERT_EQ(test::runCommand("ffmpeg -loglevel error -y -i " + f.video(n1) +
                               " -frames:v 4 -c:v ffv1 " + shorter),
              0);
    o.cameras[1].video = shorter;
    expectError(o, n1, shorter, "has 4 frames");
    o.frames = std::make_pair(0u, 4u);
    o.out_dir = f.dir.str("bad3ok");
    EXPECT_EQ(importFootage(o)["frame_count"], 4);  // cut with --frames: fine
  }
  {  // calibration for another image size
    ImportOptions o = f.options("bad4");
    Camera cam = importOpenCvCamera(f.calibration(n1), n1, 0.001);
    cam.width = 640, cam.height = 480;
    const std::string other = f.dir.str("other.yml");
    exportOpenCvCamera(cam, other, 0.001);
    o.cameras[1].calibration = other;
    expectError(o, n1, other, "calibration is for 640x480");
  }
  {  // missing keys: rename the translation, then name it with --keys
    ImportOptions o = f.options("bad5");
    std::ifstream in(f.calibration(n1));
    std::string text((std::istreambuf_iterator<char>(in)), {});
    const size_t at = text.find("Translation");
    ASSERT_NE(at, std::string::npos);
    text.replace(at, 11, "Position");
    const std::string renamed = f.dir.str("renamed.yml");
    std::ofstream(renamed) << text;
    o.cameras[1].calibration = renamed;
    expectError(o, n1, renamed, "Translation");
    applyKeyOverrides("translation=Position", &o.keys);
    o.out_dir = f.dir.str("bad5ok");
    EXPECT_EQ(importFootage(o)["frame_count"], kFrames);
  }
}


// Soft masks for every camera and frame as 8-bit PNGs: each pixel's grey level, so that every
// value 0..255 occurs and a lossy or thresholded store would show.
std::string writeMasks(const Footage& f, const std::string& tag, uint32_t frames,
                       int width = 0, int height = 0) {
  const std::string pattern_dir = f.dir.str("masks_" + tag);
  const TakeReader r(f.take);
  for (size_t c = 0; c < r.cameraCount(); ++c) {
    fs::create_directories(pattern_dir + "/" + f.names[c]);
    for (uint32_t fr = 0; fr < frames; ++fr) {
      const Image img = *r.readImage(fr, c);
      cv::Mat rgb(img.height, img.width, CV_8UC3, const_cast<uint8_t*>(img.data.data()));
      cv::Mat grey;
      cv::cvtColor(rgb, grey, cv::COLOR_RGB2GRAY);
      if (width) cv::resize(grey, grey, cv::Size(width, height));
      char buf[32];
      std::snprintf(buf, sizeof buf, "/%06u.png", fr);
      EXPECT_TRUE(cv::imwrite(pattern_dir + "/" + f.names[c] + buf, grey));
    }
  }
  return pattern_dir;
}

TEST(ImportIntegration, ImageSequencesAndMasksComeIntoTheTake) {
  const Footage& f = footage();
  const std::string masks = writeMasks(f, "full", kFrames);
  ImportOptions o = f.options("sequence");
  for (size_t c = 0; c < o.cameras.size(); ++c) {
    o.cameras[c].video = f.sequence(f.names[c]);
    if (c != 2) o.cameras[c].mask = masks + "/" + f.names[c] + "/%06d.png";
  }
  o.frames = std::make_pair(1u, 5u);
  const nlohmann::json report = importFootage(o);
  EXPECT_EQ(report["cameras"][0]["video_kind"], "image sequence");
  EXPECT_EQ(report["cameras"][0]["mask_frames"], kFrames);
  const TakeReader orig(f.take), imp(o.out_dir);
  ASSERT_EQ(imp.frameCount(), 4u);
  for (size_t c = 0; c < imp.cameraCount(); ++c) {
    EXPECT_EQ(imp.info().cameras[c].masks, c != 2);
    for (uint32_t fr = 0; fr < 4; ++fr) {
      const Image x = *orig.readImage(fr + 1, c);
      EXPECT_TRUE(x.data == imp.readImage(fr, c)->data) << f.names[c] << " frame " << fr;
      const auto m = readTakeMask(imp, c, fr);
      ASSERT_EQ(m.has_value(), c != 2);
      if (!m) continue;
      char buf[32];
      std::snprintf(buf, sizeof buf, "/%06u.png", fr + 1);
      const cv::Mat want =
          cv::imread(masks + "/" + f.names[c] + buf, cv::IMREAD_GRAYSCALE);
      ASSERT_EQ(m->format, PixelFormat::kMono8);
      EXPECT_TRUE(std::equal(m->data.begin(), m->data.end(), want.data))
          << f.names[c] << " frame " << fr << ": the mask must come back exactly";
    }
  }
  // A background given as an image sequence becomes its median, like a video.
  ImportOptions b = f.options("sequence_bg");
  b.cameras[0].background = f.sequence(f.names[0]);
  EXPECT_EQ(importFootage(b)["cameras"][0]["background_kind"], "sequence median");
}

TEST(ImportIntegration, BadSequencesAndMasksNameTheCameraFileAndFrame) {
  const Footage& f = footage();
  const std::string n1 = f.names[1];
  {  // a sequence shorter than the others
    ImportOptions o = f.options("seq_short");
    const std::string dir = f.dir.str("short_seq");
    fs::create_directories(dir);
    for (uint32_t fr = 0; fr < 4; ++fr) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "/%06u.png", fr);
      fs::copy_file(f.dir.str("png_" + n1) + buf, dir + buf);
    }
    o.cameras[1].video = dir + "/%06d.png";
    expectError(o, n1, dir + "/000004.png", "has 4 frames");
  }
  {  // a mask missing for a frame
    ImportOptions o = f.options("mask_missing");
    const std::string masks = writeMasks(f, "missing", kFrames);
    fs::remove(masks + "/" + n1 + "/000003.png");
    o.cameras[1].mask = masks + "/" + n1 + "/%06d.png";
    expectError(o, n1, masks + "/" + n1 + "/000003.png", "mask missing for frame 3");
  }
  {  // a mask of another size
    ImportOptions o = f.options("mask_size");
    const std::string masks = writeMasks(f, "small", kFrames, 320, 240);
    o.cameras[1].mask = masks + "/" + n1 + "/%06d.png";
    expectError(o, n1, masks + "/" + n1 + "/000000.png", "mask is 320x240");
  }
  {  // a pattern with nothing behind it
    ImportOptions o = f.options("seq_none");
    o.cameras[1].video = f.dir.str("nothing") + "/%06d.jpg";
    expectError(o, n1, "nothing/%06d.jpg", "no image of the sequence exists");
  }
}

// Writes the files' rig as a Middlebury `*_par.txt` (K [R t], t in millimetres); the last camera's
// line is named "view_last.png" so that its spec has to name it with par=.
std::string writePar(const Footage& f) {
  const std::string path = f.dir.str("studio_par.txt");
  std::ofstream out(path);
  out << f.file_rig.cameras.size() << "\n";
  out.precision(17);
  for (size_t c = 0; c < f.file_rig.cameras.size(); ++c) {
    const Camera& k = f.file_rig.cameras[c];
    out << (c + 1 == f.file_rig.cameras.size() ? std::string("view_last") : k.name) << ".png "
        << k.fx << " 0 " << k.cx << " 0 " << k.fy << " " << k.cy << " 0 0 1";
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) out << " " << k.cam_from_world.linear()(i, j);
    for (int i = 0; i < 3; ++i) out << " " << k.cam_from_world.translation()(i) * 1000;
    out << "\n";
  }
  return path;
}

TEST(ImportIntegration, MiddleburyParFileCalibratesTheCamerasWithoutFiles) {
  const Footage& f = footage();
  ImportOptions o = f.options("from_par");
  o.par_file = writePar(f);
  for (auto& c : o.cameras) c.calibration.clear();
  o.cameras.back().par_image = "view_last";
  const nlohmann::json report = importFootage(o);
  EXPECT_EQ(report["cameras"][0]["calibration_kind"], "middlebury par");
  const TakeReader orig(f.take), imp(o.out_dir);
  double worst = 0;
  for (size_t c = 0; c < orig.cameraCount(); ++c) {
    const Camera& a = orig.rig().cameras[c];
    const Camera& b = imp.rig().at(a.name);
    EXPECT_EQ(b.width, a.width);
    EXPECT_EQ(b.distortion.k1, 0.0) << "a par file has no distortion";
    worst = std::max({worst, std::abs(a.fx - b.fx) / a.fx, std::abs(a.cy - b.cy) / a.cy,
                      (a.center() - b.center()).norm(),
                      (a.cam_from_world.linear() - b.cam_from_world.linear()).norm()});
  }
  EXPECT_LE(worst, 1e-6);

  // A camera the file does not name: the error names the camera, the file and the way out.
  ImportOptions bad = o;
  bad.cameras.back().par_image.clear();
  bad.out_dir = f.dir.str("from_par_bad");
  expectError(bad, f.names.back(), o.par_file, "par=IMAGE");
}

TEST(ImportArgs, ParsesCameraSpecsAndRanges) {
  const ImportCameraSpec s = parseCameraSpec("cam0=a.mp4,background=b.png,calibration=c.yml");
  EXPECT_EQ(s.name, "cam0");
  EXPECT_EQ(s.video, "a.mp4");
  EXPECT_EQ(s.background, "b.png");
  EXPECT_EQ(s.calibration, "c.yml");
  EXPECT_EQ(parseCameraSpec("cam1=a.mp4,par=dino0003.png").par_image, "dino0003.png");
  EXPECT_THROW(parseCameraSpec("a.mp4"), Error);
  EXPECT_THROW(parseCameraSpec("cam0=a.mp4,colour=x"), Error);
  const ImportCameraSpec m = parseCameraSpec("3=images/3/%06d.jpg,mask=masks/3/%06d.png");
  EXPECT_EQ(m.video, "images/3/%06d.jpg");
  EXPECT_EQ(m.mask, "masks/3/%06d.png");
  try {
    parseCameraSpec("3=a.mp4,mask=");
    ADD_FAILURE() << "an empty mask= was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'mask='"), std::string::npos) << e.what();
  }
  try {
    parseCameraSpec("3=a.mp4,matte=m.png");
    ADD_FAILURE() << "an unknown key was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("mask"), std::string::npos) << e.what();
  }
  EXPECT_EQ(parseFrameRange("3:9"), std::make_pair(3u, 9u));
  EXPECT_THROW(parseFrameRange("9:3"), Error);
  EXPECT_THROW(parseFrameRange("x:3"), Error);
  CvCalibrationKeys k;
  applyKeyOverrides("camera_matrix=Kmat,rotation=rot", &k);
  EXPECT_EQ(k.camera_matrix.front(), "Kmat");
  EXPECT_EQ(k.rotation.front(), "rot");
  EXPECT_THROW(applyKeyOverrides("colour=x", &k), Error);
}

}  // namespace
}  // namespace mugen::importer

namespace mugen::importer {
namespace {

// Real footage (CMU Panoptic, ../shared/data): two frames of six cameras with their images and
// masks come in as a take with the masks intact and the cameras above the floor.
TEST(ImportPanoptic, ImageSequencesWithMasksFromRealCameras) {
  MUGEN_REQUIRE_SHARED(data, "panoptic-basketball");
  test::TempDir dir;
  ImportOptions o;
  for (const char* n : {"1", "5", "9", "14", "20", "25"}) {
    ImportCameraSpec s;
    s.name = n;
    s.video = data + "/images/" + n + "/%06d.jpg";
    s.mask = data + "/masks/" + n + "/%06d.png";
    s.calibration = data + "/calibration/" + n + ".yml";
    o.cameras.push_back(s);
  }
  o.world_up = "-y";
  o.frames = std::make_pair(10u, 12u);
  o.out_dir = dir.str("take");
  o.progress = false;
  importFootage(o);
  const TakeReader take(o.out_dir);
  ASSERT_EQ(take.frameCount(), 2u);
  for (size_t c = 0; c < take.cameraCount(); ++c) {
    const Camera& cam = take.rig().at(take.info().cameras[c].name);
    EXPECT_GT(cam.center().z(), 0.5) << cam.name << ": the dome's cameras are above the floor";
    const auto m = readTakeMask(take, c, 1);
    ASSERT_TRUE(m.has_value());
    const cv::Mat want = cv::imread(data + "/masks/" + cam.name + "/000011.png", cv::IMREAD_GRAYSCALE);
    ASSERT_EQ(want.cols, m->width);
    EXPECT_TRUE(std::equal(m->data.begin(), m->data.end(), want.data)) << cam.name;
    size_t fg = 0;
    for (uint8_t v : m->data) fg += v >= 128;
    EXPECT_GT(fg, 500u) << cam.name << ": the people are in view";
  }
}

}  // namespace
}  // namespace mugen::importer
