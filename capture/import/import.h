// `mugen-capture import`: existing multi-view footage (one video per camera, a background video
// or image per camera, OpenCV FileStorage calibrations) turned into a take that every later
// stage reads as if it had been recorded. docs/import.md describes the command.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "core/cli_fwd.h"
#include "core/rig.h"

namespace mugen::importer {

struct ImportCameraSpec {
  std::string name;
  std::string video;        // a video file, or an image sequence's printf pattern (%06d)
  std::string background;   // a video or an image; empty: no plate
  std::string calibration;  // OpenCV FileStorage (XML/YAML)
  std::string par_image;    // the image name to look up in ImportOptions::par_file (default: name)
  // Per-frame silhouettes (8-bit grey, 255 = performer): an image pattern or a video, frame k
  // belonging to source frame k; empty: none, reconstruction segments the images.
  std::string mask;
};

struct ImportOptions {
  std::vector<ImportCameraSpec> cameras;
  double metres_per_unit = 1.0;  // of the calibration files' translations
  std::string world_up = "+z";   // the calibration world's up axis
  std::optional<std::pair<uint32_t, uint32_t>> frames;  // [A, B): source frames kept
  double fps = 0;                                       // 0: from the first video (else 30)
  CvCalibrationKeys keys;
  // A Middlebury-style `*_par.txt` (name K R t per image, no distortion) calibrating every camera
  // that has no calibration= file of its own; a camera is the line named par_image or its name.
  std::string par_file;
  std::string out_dir;
  bool progress = true;
};

// "NAME=SOURCE[,background=FILE][,calibration=FILE][,mask=SOURCE][,par=IMAGE]"; throws
// mugen::Error naming the text.
ImportCameraSpec parseCameraSpec(const std::string& text);
// "camera_matrix=K,distortion=D,...": each name is tried before the defaults.
void applyKeyOverrides(const std::string& text, CvCalibrationKeys* keys);
// "A:B" -> [A, B)
std::pair<uint32_t, uint32_t> parseFrameRange(const std::string& text);

// Imports into options.out_dir; returns the report. Throws mugen::Error naming the camera, file
// and frame for a source that cannot be opened or decoded, cameras of different lengths (without
// --frames), a mask missing for a frame or of another size, a calibration whose size differs
// from its images, or missing calibration keys.
nlohmann::json importFootage(const ImportOptions& options);

void addImportCommand(CLI::App& app);

}  // namespace mugen::importer
