#include "capture/import/import.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <sstream>

#include "core/cli.h"
#include "core/error.h"
#include "core/progress.h"
#include "core/report.h"
#include "core/take.h"

namespace mugen::importer {

namespace fs = std::filesystem;

namespace {

std::string where(const ImportCameraSpec& c, const std::string& file) {
  return "camera " + c.name + ": " + file;
}

cv::VideoCapture openVideo(const ImportCameraSpec& c, const std::string& path) {
  MUGEN_CHECK(fs::is_regular_file(path), where(c, path), "video file does not exist");
  cv::VideoCapture cap(path, cv::CAP_FFMPEG);
  MUGEN_CHECK(cap.isOpened(), where(c, path),
              "cannot open video (OpenCV's FFmpeg back end does not read it)");
  return cap;
}

struct VideoProbe {
  uint64_t frames = 0;
  int width = 0, height = 0;
  double fps = 0;
};

// Seeking and CAP_PROP_FRAME_COUNT are estimates for many containers; only a sequential
// decode gives the true frame count.
VideoProbe probeVideo(const ImportCameraSpec& c, const std::string& path) {
  cv::VideoCapture cap = openVideo(c, path);
  VideoProbe p;
  p.fps = cap.get(cv::CAP_PROP_FPS);
  cv::Mat m;
  while (cap.read(m)) {
    if (p.frames == 0) {
      p.width = m.cols;
      p.height = m.rows;
    }
    MUGEN_CHECK(m.cols == p.width && m.rows == p.height, where(c, path),
                "frame " << p.frames << " is " << m.cols << "x" << m.rows << ", frame 0 was "
                         << p.width << "x" << p.height);
    ++p.frames;
  }
  MUGEN_CHECK(p.frames > 0, where(c, path), "no frame could be decoded");
  return p;
}

Image toImage(const cv::Mat& bgr) {
  cv::Mat rgb;
  if (bgr.channels() == 1)
    cv::cvtColor(bgr, rgb, cv::COLOR_GRAY2RGB);
  else if (bgr.channels() == 4)
    cv::cvtColor(bgr, rgb, cv::COLOR_BGRA2RGB);
  else
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  if (rgb.depth() != CV_8U) rgb.convertTo(rgb, CV_8U, rgb.depth() == CV_16U ? 1.0 / 257 : 1.0);
  Image img;
  img.width = rgb.cols;
  img.height = rgb.rows;
  img.format = PixelFormat::kRgb8;
  img.data.resize(img.expectedSize());
  for (int y = 0; y < rgb.rows; ++y)
    std::copy_n(rgb.ptr<uint8_t>(y), static_cast<size_t>(rgb.cols) * 3,
                img.data.data() + static_cast<size_t>(y) * rgb.cols * 3);
  return img;
}

bool isImageFile(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char ch) { return std::tolower(ch); });
  for (const char* e : {".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".ppm", ".pgm", ".exr"})
    if (ext == e) return true;
  return false;
}

// The per-pixel median of every frame of a background video (lower median for an even count),
// so that a passer-by in a few frames does not stay in the plate.
Image backgroundPlate(const ImportCameraSpec& c, int width, int height) {
  const std::string& path = c.background;
  Image plate;
  if (isImageFile(path)) {
    MUGEN_CHECK(fs::is_regular_file(path), where(c, path), "background image does not exist");
    cv::Mat m = cv::imread(path, cv::IMREAD_COLOR);
    MUGEN_CHECK(!m.empty(), where(c, path), "cannot read background image");
    plate = toImage(m);
  } else {
    cv::VideoCapture cap = openVideo(c, path);
    std::vector<Image> frames;
    cv::Mat m;
    while (cap.read(m)) {
      frames.push_back(toImage(m));
      MUGEN_CHECK(frames.back().width == frames.front().width &&
                      frames.back().height == frames.front().height,
                  where(c, path), "background frame " << frames.size() - 1 << " changes size");
    }
    MUGEN_CHECK(!frames.empty(), where(c, path), "no background frame could be decoded");
    plate = frames.front();
    if (frames.size() > 1) {
      std::vector<uint8_t> v(frames.size());
      const size_t mid = (frames.size() - 1) / 2;
      for (size_t i = 0; i < plate.data.size(); ++i) {
        for (size_t f = 0; f < frames.size(); ++f) v[f] = frames[f].data[i];
        std::nth_element(v.begin(), v.begin() + mid, v.end());
        plate.data[i] = v[mid];
      }
    }
  }
  MUGEN_CHECK(plate.width == width && plate.height == height, where(c, path),
              "background is " << plate.width << "x" << plate.height << " but the video is "
                               << width << "x" << height);
  return plate;
}

Eigen::Vector3d parseUp(const std::string& s) {
  if (s == "+z" || s == "z") return Eigen::Vector3d::UnitZ();
  if (s == "-z") return -Eigen::Vector3d::UnitZ();
  if (s == "+y" || s == "y") return Eigen::Vector3d::UnitY();
  if (s == "-y") return -Eigen::Vector3d::UnitY();
  throw Error("import --world-up", "'" + s + "' is not one of +z -z +y -y");
}

}  // namespace

ImportCameraSpec parseCameraSpec(const std::string& text) {
  const std::string w = "import --camera '" + text + "'";
  ImportCameraSpec s;
  std::vector<std::string> parts;
  std::stringstream in(text);
  for (std::string p; std::getline(in, p, ',');) parts.push_back(p);
  MUGEN_CHECK(!parts.empty(), w, "expected NAME=VIDEO[,background=FILE][,calibration=FILE]");
  const size_t eq = parts[0].find('=');
  MUGEN_CHECK(eq != std::string::npos && eq > 0 && eq + 1 < parts[0].size(), w,
              "expected NAME=VIDEO first");
  s.name = parts[0].substr(0, eq);
  s.video = parts[0].substr(eq + 1);
  MUGEN_CHECK(s.name.size() <= 63 && std::all_of(s.name.begin(), s.name.end(),
                                                 [](unsigned char ch) {
                                                   return std::isalnum(ch) || ch == '_' ||
                                                          ch == '-' || ch == '.';
                                                 }),
              w, "camera name '" << s.name << "' must be letters, digits, _ - . (at most 63)");
  for (size_t i = 1; i < parts.size(); ++i) {
    const size_t e = parts[i].find('=');
    MUGEN_CHECK(e != std::string::npos, w, "'" << parts[i] << "' is not KEY=FILE");
    const std::string k = parts[i].substr(0, e), v = parts[i].substr(e + 1);
    if (k == "background")
      s.background = v;
    else if (k == "calibration")
      s.calibration = v;
    else if (k == "par")
      s.par_image = v;
    else
      throw Error(w, "unknown key '" + k + "' (background, calibration, par)");
  }
  return s;
}

void applyKeyOverrides(const std::string& text, CvCalibrationKeys* keys) {
  std::stringstream in(text);
  for (std::string p; std::getline(in, p, ',');) {
    if (p.empty()) continue;
    const size_t e = p.find('=');
    MUGEN_CHECK(e != std::string::npos && e + 1 < p.size(), "import --keys '" + text + "'",
                "'" << p << "' is not VALUE=KEY");
    const std::string k = p.substr(0, e), v = p.substr(e + 1);
    std::vector<std::string>* list = nullptr;
    if (k == "camera_matrix") list = &keys->camera_matrix;
    else if (k == "distortion") list = &keys->distortion;
    else if (k == "rotation") list = &keys->rotation;
    else if (k == "translation") list = &keys->translation;
    else if (k == "width") list = &keys->width;
    else if (k == "height") list = &keys->height;
    else
      throw Error("import --keys '" + text + "'",
                  "unknown value '" + k +
                      "' (camera_matrix, distortion, rotation, translation, width, height)");
    list->insert(list->begin(), v);
  }
}

std::pair<uint32_t, uint32_t> parseFrameRange(const std::string& text) {
  const std::string w = "import --frames '" + text + "'";
  const size_t c = text.find(':');
  MUGEN_CHECK(c != std::string::npos, w, "expected A:B (first frame, one past the last)");
  try {
    size_t n1 = 0, n2 = 0;
    const unsigned long a = std::stoul(text.substr(0, c), &n1);
    const unsigned long b = std::stoul(text.substr(c + 1), &n2);
    MUGEN_CHECK(n1 == c && n2 == text.size() - c - 1, w, "not two integers");
    MUGEN_CHECK(b > a, w, "B must be greater than A");
    MUGEN_CHECK(b < (1ul << 31), w, "too large");
    return {static_cast<uint32_t>(a), static_cast<uint32_t>(b)};
  } catch (const std::logic_error&) {
    throw Error(w, "not two integers");
  }
}

// The camera's line of a Middlebury-style parameter file. The file has no image size and no
// distortion: the size is the video's, the distortion zero; translations are in the file's unit.
static Camera parCamera(const std::string& par, const ImportCameraSpec& c, int width, int height,
                        double metres_per_unit) {
  const std::string image = c.par_image.empty() ? c.name : c.par_image;
  Rig rig;
  try {
    rig = importMiddleburyPar(par, width, height);
  } catch (const Error& e) {
    throw Error("camera " + c.name + ": " + e.where(), e.why());
  }
  for (const Camera& k : rig.cameras) {
    if (k.name != image) continue;
    Camera cam = k;
    cam.name = c.name;
    cam.cam_from_world.translation() *= metres_per_unit;
    return cam;
  }
  std::string names;
  for (size_t i = 0; i < rig.cameras.size() && i < 8; ++i)
    names += (i ? ", " : "") + rig.cameras[i].name;
  if (rig.cameras.size() > 8) names += ", ...";
  throw Error("camera " + c.name + ": " + par,
              "no image named '" + image + "' in the parameter file (it has " + names +
                  "); name it with --camera " + c.name + "=VIDEO,par=IMAGE");
}

nlohmann::json importFootage(const ImportOptions& o) {
  Stopwatch clock;
  MUGEN_CHECK(!o.cameras.empty(), "import", "no --camera given");
  MUGEN_CHECK(!o.out_dir.empty(), "import --out", "no take folder given");
  MUGEN_CHECK(o.metres_per_unit > 0 && std::isfinite(o.metres_per_unit),
              "import --calibration-unit", "must be positive");
  const Eigen::Vector3d up = parseUp(o.world_up);
  for (size_t i = 0; i < o.cameras.size(); ++i) {
    MUGEN_CHECK(!o.cameras[i].calibration.empty() || !o.par_file.empty(),
                "camera " + o.cameras[i].name,
                "no calibration= file given (--camera NAME=VIDEO,calibration=FILE) and no --par "
                "file");
    for (size_t j = 0; j < i; ++j)
      MUGEN_CHECK(o.cameras[i].name != o.cameras[j].name, "camera " + o.cameras[i].name,
                  "given twice");
  }

  // Everything is checked before the take is created, so bad input leaves no half take.
  std::vector<VideoProbe> probes;
  for (const auto& c : o.cameras) probes.push_back(probeVideo(c, c.video));
  uint32_t first = 0, end = 0;
  if (o.frames) {
    first = o.frames->first;
    end = o.frames->second;
    for (size_t i = 0; i < o.cameras.size(); ++i)
      MUGEN_CHECK(probes[i].frames >= end, where(o.cameras[i], o.cameras[i].video),
                  "has " << probes[i].frames << " frames; --frames " << first << ":" << end
                         << " needs " << end);
  } else {
    for (size_t i = 1; i < o.cameras.size(); ++i)
      MUGEN_CHECK(probes[i].frames == probes[0].frames, where(o.cameras[i], o.cameras[i].video),
                  "has " << probes[i].frames << " frames but camera " << o.cameras[0].name
                         << " (" << o.cameras[0].video << ") has " << probes[0].frames
                         << "; cut them to a common range with --frames A:B");
    end = static_cast<uint32_t>(probes[0].frames);
  }

  const Eigen::Isometry3d mugen_from_file = zUpFromUp(up);
  Rig file_rig;
  file_rig.name = fs::path(o.out_dir).filename().string();
  if (file_rig.name.empty()) file_rig.name = "import";
  for (size_t i = 0; i < o.cameras.size(); ++i) {
    const auto& c = o.cameras[i];
    Camera cam;
    if (c.calibration.empty()) {
      cam = parCamera(o.par_file, c, probes[i].width, probes[i].height, o.metres_per_unit);
    } else {
      try {
        cam = importOpenCvCamera(c.calibration, c.name, o.metres_per_unit, o.keys,
                                 probes[i].width, probes[i].height);
      } catch (const Error& e) {
        throw Error("camera " + c.name + ": " + e.where(), e.why());
      }
    }
    MUGEN_CHECK(cam.width == probes[i].width && cam.height == probes[i].height,
                where(c, c.calibration),
                "calibration is for " << cam.width << "x" << cam.height << " images but video "
                                      << c.video << " is " << probes[i].width << "x"
                                      << probes[i].height);
    cam.serial = "import:" + c.video;
    file_rig.cameras.push_back(cam);
  }
  const Rig rig = transformRig(file_rig, mugen_from_file);
  rig.validate("import");

  std::vector<std::optional<Image>> plates(o.cameras.size());
  for (size_t i = 0; i < o.cameras.size(); ++i)
    if (!o.cameras[i].background.empty())
      plates[i] = backgroundPlate(o.cameras[i], probes[i].width, probes[i].height);

  double fps = o.fps;
  if (fps <= 0) fps = probes[0].fps > 0 && std::isfinite(probes[0].fps) ? probes[0].fps : 30;
  MUGEN_CHECK(fps > 0 && fps <= 1000, "import --fps", "frame rate " << fps << " not in (0, 1000]");

  TakeInfo info;
  info.source = "import";
  info.fps = fps;
  for (size_t i = 0; i < o.cameras.size(); ++i) {
    TakeCamera tc;
    tc.name = o.cameras[i].name;
    tc.serial = "import:" + o.cameras[i].video;
    tc.width = probes[i].width;
    tc.height = probes[i].height;
    tc.format = PixelFormat::kRgb8;
    info.cameras.push_back(tc);
  }

  std::vector<cv::VideoCapture> caps;
  for (const auto& c : o.cameras) caps.push_back(openVideo(c, c.video));
  TakeWriter writer(o.out_dir, rig, info, {.encoding = defaultFrameEncoding()});
  try {
    for (size_t i = 0; i < plates.size(); ++i)
      if (plates[i]) writer.writeBackground(i, *plates[i]);
    cv::Mat m;
    // Frames before the range are decoded and dropped: seeking lands on key frames in many
    // codecs, so only sequential reading is frame-accurate.
    for (uint32_t f = 0; f < first; ++f)
      for (size_t i = 0; i < caps.size(); ++i)
        MUGEN_CHECK(caps[i].read(m), where(o.cameras[i], o.cameras[i].video),
                    "decoding failed at frame " << f);
    std::optional<Progress> progress;
    if (o.progress) progress.emplace("import", end - first);
    for (uint32_t f = first; f < end; ++f) {
      std::vector<std::optional<Image>> set(caps.size());
      for (size_t i = 0; i < caps.size(); ++i) {
        MUGEN_CHECK(caps[i].read(m), where(o.cameras[i], o.cameras[i].video),
                    "decoding failed at frame " << f);
        set[i] = toImage(m);
        MUGEN_CHECK(set[i]->width == probes[i].width && set[i]->height == probes[i].height,
                    where(o.cameras[i], o.cameras[i].video), "frame " << f << " changes size");
      }
      writer.writeSet(f - first, (f - first) / fps, set);
      if (progress) progress->tick();
    }
    writer.finish();
  } catch (const Error& e) {
    writer.finish("aborted", e.where() + ": " + e.why());
    throw;
  }

  nlohmann::json cams = nlohmann::json::array();
  for (size_t i = 0; i < o.cameras.size(); ++i) {
    const auto& c = o.cameras[i];
    cams.push_back({{"name", c.name},
                    {"video", c.video},
                    {"video_frames", probes[i].frames},
                    {"video_fps", probes[i].fps},
                    {"width", probes[i].width},
                    {"height", probes[i].height},
                    {"calibration", c.calibration.empty() ? o.par_file : c.calibration},
                    {"calibration_kind", c.calibration.empty() ? "middlebury par" : "opencv"},
                    {"background", c.background.empty() ? nlohmann::json(nullptr)
                                                        : nlohmann::json(c.background)},
                    {"background_kind", c.background.empty()   ? "none"
                                        : isImageFile(c.background) ? "image"
                                                                    : "video median"}});
  }
  return {{"command", "import"},
          {"out", o.out_dir},
          {"cameras", cams},
          {"frame_range", {first, end}},
          {"frame_count", end - first},
          {"fps", fps},
          {"calibration_metres_per_unit", o.metres_per_unit},
          {"world_up", o.world_up},
          {"pixel_format", "RGB8"},
          {"seconds", clock.seconds()}};
}

void addImportCommand(CLI::App& app) {
  struct Args {
    std::vector<std::string> cameras;
    std::string unit = "m", up = "+z", frames, keys, par, out, report;
    double fps = 0;
  };
  static Args a;
  auto* cmd = app.add_subcommand("import", "import existing multi-view footage (one video per "
                                           "camera, OpenCV calibrations) into a take");
  cmd->add_option("--camera", a.cameras,
                  "NAME=VIDEO[,background=VIDEO_OR_IMAGE][,calibration=FILE][,par=IMAGE], once "
                  "per camera")
      ->required();
  cmd->add_option("--calibration-unit", a.unit, "unit of the calibrations' translations: mm or m")
      ->capture_default_str();
  cmd->add_option("--world-up", a.up, "the calibration world's up axis: +z -z +y -y")
      ->capture_default_str();
  cmd->add_option("--frames", a.frames, "A:B: keep source frames A..B-1 (default: all)");
  cmd->add_option("--fps", a.fps, "frame rate (default: the first video's)");
  cmd->add_option("--keys", a.keys,
                  "extra FileStorage key names, e.g. camera_matrix=Kmat,rotation=rot "
                  "(camera_matrix distortion rotation translation width height)");
  cmd->add_option("--par", a.par,
                  "a Middlebury-style *_par.txt (name K R t per image) for the cameras without "
                  "calibration=; each camera is the line of its par= image name or its own name");
  cmd->add_option("--out", a.out, "take folder to create")->required();
  cmd->add_option("--report", a.report, "write a JSON report here");
  cmd->callback([] {
    const int rc = runMain("capture", [] {
      ImportOptions o;
      for (const auto& c : a.cameras) o.cameras.push_back(parseCameraSpec(c));
      if (a.unit == "mm")
        o.metres_per_unit = 0.001;
      else if (a.unit == "m")
        o.metres_per_unit = 1;
      else
        throw Error("import --calibration-unit", "'" + a.unit + "' is not mm or m");
      o.world_up = a.up;
      if (!a.frames.empty()) o.frames = parseFrameRange(a.frames);
      o.fps = a.fps;
      if (!a.keys.empty()) applyKeyOverrides(a.keys, &o.keys);
      o.par_file = a.par;
      o.out_dir = a.out;
      const nlohmann::json report = importFootage(o);
      writeReport(a.report, report);
      return 0;
    });
    if (rc) throw CLI::RuntimeError(rc);
  });
}

}  // namespace mugen::importer
