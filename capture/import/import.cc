#include "capture/import/import.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "core/cli.h"
#include "core/error.h"
#include "core/image_cv.h"
#include "core/progress.h"
#include "core/report.h"
#include "core/take.h"
#include "core/take_masks.h"
#include "capture/import/frame_source.h"

namespace mugen::importer {

namespace fs = std::filesystem;

namespace {

std::string where(const ImportCameraSpec& c, const std::string& file) {
  return "camera " + c.name + ": " + file;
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
  return imageFromMat(rgb, PixelFormat::kRgb8);
}

bool isImageFile(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char ch) { return std::tolower(ch); });
  for (const char* e : {".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".ppm", ".pgm", ".exr"})
    if (ext == e) return true;
  return false;
}

// The per-pixel median of every frame of a background video or image sequence (lower median for
// an even count), so that a passer-by in a few frames does not stay in the plate.
Image backgroundPlate(const ImportCameraSpec& c, int width, int height) {
  const std::string& path = c.background;
  Image plate;
  if (isImageFile(path) && !FrameSource::isPattern(path)) {
    MUGEN_CHECK(fs::is_regular_file(path), where(c, path), "background image does not exist");
    cv::Mat m = cv::imread(path, cv::IMREAD_COLOR);
    MUGEN_CHECK(!m.empty(), where(c, path), "cannot read background image");
    plate = toImage(m);
  } else {
    FrameSource src("camera " + c.name, path, false);
    std::vector<Image> frames;
    cv::Mat m;
    while (src.read(&m)) {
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
              "background is " << plate.width << "x" << plate.height << " but the images are "
                               << width << "x" << height);
  return plate;
}

Image toMask(const cv::Mat& grey) { return imageFromMat(grey, PixelFormat::kMono8); }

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
  MUGEN_CHECK(!parts.empty(), w,
              "expected NAME=VIDEO_OR_PATTERN[,background=FILE][,calibration=FILE][,mask=FILE]");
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
    else if (k == "mask")
      s.mask = v;
    else
      throw Error(w, "unknown key '" + k + "' (background, calibration, mask, par)");
    MUGEN_CHECK(!v.empty(), w, "'" << k << "=' names no file");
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

namespace {

void checkOptions(const ImportOptions& o) {
  MUGEN_CHECK(!o.cameras.empty(), "import", "no --camera given");
  MUGEN_CHECK(!o.out_dir.empty(), "import --out", "no take folder given");
  MUGEN_CHECK(o.metres_per_unit > 0 && std::isfinite(o.metres_per_unit),
              "import --calibration-unit", "must be positive");
  for (size_t i = 0; i < o.cameras.size(); ++i) {
    MUGEN_CHECK(!o.cameras[i].calibration.empty() || !o.par_file.empty(),
                "camera " + o.cameras[i].name,
                "no calibration= file given (--camera NAME=VIDEO,calibration=FILE) and no --par "
                "file");
    for (size_t j = 0; j < i; ++j)
      MUGEN_CHECK(o.cameras[i].name != o.cameras[j].name, "camera " + o.cameras[i].name,
                  "given twice");
  }
}

// Every camera's images and masks decoded once: counts and sizes agree, the range [first, end)
// is in every source, and every mask has the size of its camera's images.
struct Probes {
  std::vector<SourceProbe> images, masks;
  uint32_t first = 0, end = 0;
};

std::string lengthWhy(const FrameSource& src, const SourceProbe& p) {
  std::ostringstream s;
  s << "has " << p.frames << " frames";
  if (src.isSequence()) s << " (" << src.file(p.frames) << " does not exist)";
  return s.str();
}

Probes probeSources(const ImportOptions& o) {
  Probes p;
  std::vector<FrameSource> sources;
  sources.reserve(o.cameras.size());
  for (const auto& c : o.cameras) {
    sources.emplace_back("camera " + c.name, c.video, false);
    p.images.push_back(sources.back().probe());
  }
  if (o.frames) {
    p.first = o.frames->first;
    p.end = o.frames->second;
    for (size_t i = 0; i < o.cameras.size(); ++i)
      MUGEN_CHECK(p.images[i].frames >= p.end, sources[i].where(),
                  lengthWhy(sources[i], p.images[i]) << "; --frames " << p.first << ":" << p.end
                                                     << " needs " << p.end);
  } else {
    for (size_t i = 1; i < o.cameras.size(); ++i)
      MUGEN_CHECK(p.images[i].frames == p.images[0].frames, sources[i].where(),
                  lengthWhy(sources[i], p.images[i])
                      << " but camera " << o.cameras[0].name << " (" << o.cameras[0].video
                      << ") has " << p.images[0].frames
                      << "; cut them to a common range with --frames A:B");
    p.end = static_cast<uint32_t>(p.images[0].frames);
  }
  p.masks.resize(o.cameras.size());
  for (size_t i = 0; i < o.cameras.size(); ++i) {
    const auto& c = o.cameras[i];
    if (c.mask.empty()) continue;
    const FrameSource m("camera " + c.name + " mask", c.mask, true);
    p.masks[i] = m.probe();
    MUGEN_CHECK(p.masks[i].frames >= p.end, m.where(),
                "mask missing for frame " << p.masks[i].frames
                                          << (m.isSequence() ? ": " + m.file(p.masks[i].frames) +
                                                                   " does not exist"
                                                             : std::string(" (the video ends)"))
                                          << "; the images have frames up to " << p.end - 1);
    MUGEN_CHECK(p.masks[i].width == p.images[i].width && p.masks[i].height == p.images[i].height,
                "camera " + c.name + " mask: " + m.file(0),
                "frame 0: mask is " << p.masks[i].width << "x" << p.masks[i].height
                                    << " but the images (" << c.video << ") are "
                                    << p.images[i].width << "x" << p.images[i].height);
  }
  return p;
}

Rig importRig(const ImportOptions& o, const Probes& p) {
  const Eigen::Isometry3d mugen_from_file = zUpFromUp(parseUp(o.world_up));
  Rig file_rig;
  file_rig.name = fs::path(o.out_dir).filename().string();
  if (file_rig.name.empty()) file_rig.name = "import";
  for (size_t i = 0; i < o.cameras.size(); ++i) {
    const auto& c = o.cameras[i];
    const SourceProbe& pr = p.images[i];
    Camera cam;
    if (c.calibration.empty()) {
      cam = parCamera(o.par_file, c, pr.width, pr.height, o.metres_per_unit);
    } else {
      try {
        cam = importOpenCvCamera(c.calibration, c.name, o.metres_per_unit, o.keys, pr.width,
                                 pr.height);
      } catch (const Error& e) {
        throw Error("camera " + c.name + ": " + e.where(), e.why());
      }
    }
    MUGEN_CHECK(cam.width == pr.width && cam.height == pr.height, where(c, c.calibration),
                "calibration is for " << cam.width << "x" << cam.height << " images but "
                                      << c.video << " is " << pr.width << "x" << pr.height);
    cam.serial = "import:" + c.video;
    file_rig.cameras.push_back(cam);
  }
  const Rig rig = transformRig(file_rig, mugen_from_file);
  rig.validate("import");
  return rig;
}

// Frames before the range are decoded and dropped: seeking lands on key frames in many codecs,
// so only sequential reading is frame-accurate.
void writeFrames(const ImportOptions& o, const Probes& p, double fps, TakeWriter* writer) {
  std::vector<FrameSource> images;
  std::vector<std::optional<FrameSource>> masks(o.cameras.size());
  images.reserve(o.cameras.size());
  for (size_t i = 0; i < o.cameras.size(); ++i) {
    const auto& c = o.cameras[i];
    images.emplace_back("camera " + c.name, c.video, false);
    if (!c.mask.empty()) masks[i].emplace("camera " + c.name + " mask", c.mask, true);
  }
  cv::Mat m;
  auto next = [&](FrameSource& src, uint32_t f) {
    MUGEN_CHECK(src.read(&m), src.where(), "decoding failed at frame " << f);
  };
  for (uint32_t f = 0; f < p.first; ++f)
    for (size_t i = 0; i < images.size(); ++i) {
      next(images[i], f);
      if (masks[i]) next(*masks[i], f);
    }
  std::optional<Progress> progress;
  if (o.progress) progress.emplace("import", p.end - p.first);
  for (uint32_t f = p.first; f < p.end; ++f) {
    std::vector<std::optional<Image>> set(images.size());
    for (size_t i = 0; i < images.size(); ++i) {
      next(images[i], f);
      set[i] = toImage(m);
      MUGEN_CHECK(set[i]->width == p.images[i].width && set[i]->height == p.images[i].height,
                  images[i].where(), "frame " << f << " changes size");
      if (!masks[i]) continue;
      next(*masks[i], f);
      MUGEN_CHECK(m.cols == p.images[i].width && m.rows == p.images[i].height,
                  "camera " + o.cameras[i].name + " mask: " + masks[i]->file(f),
                  "frame " << f << ": mask is " << m.cols << "x" << m.rows << " but the images are "
                           << p.images[i].width << "x" << p.images[i].height);
      writeTakeMask(o.out_dir, writer->info().cameras[i], f - p.first, toMask(m));
    }
    writer->writeSet(f - p.first, (f - p.first) / fps, set);
    if (progress) progress->tick();
  }
}

}  // namespace

nlohmann::json importFootage(const ImportOptions& o) {
  Stopwatch clock;
  checkOptions(o);
  parseUp(o.world_up);
  // Everything is checked before the take is created, so bad input leaves no half take.
  const Probes p = probeSources(o);
  const Rig rig = importRig(o, p);

  std::vector<std::optional<Image>> plates(o.cameras.size());
  for (size_t i = 0; i < o.cameras.size(); ++i)
    if (!o.cameras[i].background.empty())
      plates[i] = backgroundPlate(o.cameras[i], p.images[i].width, p.images[i].height);

  double fps = o.fps;
  if (fps <= 0) fps = p.images[0].fps > 0 && std::isfinite(p.images[0].fps) ? p.images[0].fps : 30;
  MUGEN_CHECK(fps > 0 && fps <= 1000, "import --fps", "frame rate " << fps << " not in (0, 1000]");

  TakeInfo info;
  info.source = "import";
  info.fps = fps;
  for (size_t i = 0; i < o.cameras.size(); ++i) {
    TakeCamera tc;
    tc.name = o.cameras[i].name;
    tc.serial = "import:" + o.cameras[i].video;
    tc.width = p.images[i].width;
    tc.height = p.images[i].height;
    tc.format = PixelFormat::kRgb8;
    tc.masks = !o.cameras[i].mask.empty();
    info.cameras.push_back(tc);
  }

  TakeWriter writer(o.out_dir, rig, info, {.encoding = defaultFrameEncoding()});
  try {
    for (size_t i = 0; i < plates.size(); ++i)
      if (plates[i]) writer.writeBackground(i, *plates[i]);
    writeFrames(o, p, fps, &writer);
    writer.finish();
  } catch (const Error& e) {
    writer.finish("aborted", e.where() + ": " + e.why());
    throw;
  }

  nlohmann::json cams = nlohmann::json::array();
  for (size_t i = 0; i < o.cameras.size(); ++i) {
    const auto& c = o.cameras[i];
    auto orNull = [](const std::string& s) {
      return s.empty() ? nlohmann::json(nullptr) : nlohmann::json(s);
    };
    cams.push_back({{"name", c.name},
                    {"video", c.video},
                    {"video_kind", FrameSource::isPattern(c.video) ? "image sequence" : "video"},
                    {"video_frames", p.images[i].frames},
                    {"video_fps", p.images[i].fps},
                    {"width", p.images[i].width},
                    {"height", p.images[i].height},
                    {"calibration", c.calibration.empty() ? o.par_file : c.calibration},
                    {"calibration_kind", c.calibration.empty() ? "middlebury par" : "opencv"},
                    {"mask", orNull(c.mask)},
                    {"mask_frames", p.masks[i].frames},
                    {"background", orNull(c.background)},
                    {"background_kind",
                     c.background.empty() ? "none"
                     : FrameSource::isPattern(c.background) ? "sequence median"
                     : isImageFile(c.background)            ? "image"
                                                            : "video median"}});
  }
  return {{"command", "import"},
          {"out", o.out_dir},
          {"cameras", cams},
          {"frame_range", {p.first, p.end}},
          {"frame_count", p.end - p.first},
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
  auto* cmd = app.add_subcommand("import", "import existing multi-view footage (a video or an "
                                           "image sequence per camera, masks, OpenCV "
                                           "calibrations) into a take");
  cmd->add_option("--camera", a.cameras,
                  "NAME=SOURCE[,background=FILE][,calibration=FILE][,mask=SOURCE][,par=IMAGE], "
                  "once per camera; a SOURCE is a video or an image sequence (images/%06d.jpg)")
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
