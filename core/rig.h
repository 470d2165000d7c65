// A rig: a named set of calibrated cameras and the capture volume they look at, in one JSON
// file (rig.json, documented in docs/formats.md). Importers for other calibration formats.
#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "core/camera.h"

namespace mugen {

struct Rig {
  std::string name;
  std::vector<Camera> cameras;
  // Axis-aligned box in the world (metres) that the reconstruction carves; optional.
  std::optional<Eigen::AlignedBox3d> capture_volume;

  const Camera* find(const std::string& camera_name) const;  // nullptr when absent
  const Camera& at(const std::string& camera_name) const;    // throws mugen::Error when absent

  // Checks every camera (Camera::validate) and that names are unique.
  void validate(const std::string& where) const;

  static Rig load(const std::string& path);  // rig.json; throws mugen::Error (file, field, why)
  void save(const std::string& path) const;  // atomic: temp file + rename
};

// Middlebury multi-view `*_par.txt`: first line the image count, then one line per image:
// `name k11..k33 r11..r33 t1 t2 t3`, projection K [R t], origin top-left. The image size is not
// in the file: pass it (Middlebury's are 640x480). Camera names are the image names without
// extension.
Rig importMiddleburyPar(const std::string& path, int width, int height);

// Key names to look for in an OpenCV FileStorage calibration file; the first that is present
// wins. The defaults cover OpenCV's calibration sample and common lab tools.
struct CvCalibrationKeys {
  std::vector<std::string> camera_matrix = {"camera_matrix", "CameraMatrix", "K", "cameraMatrix"};
  std::vector<std::string> distortion = {"distortion_coefficients", "DistortionCoeffs",
                                         "dist_coeffs", "distCoeffs", "D"};
  std::vector<std::string> rotation = {"Rotation", "rotation", "R", "rvec", "rotation_vector"};
  std::vector<std::string> translation = {"Translation", "translation", "T", "tvec",
                                          "translation_vector"};
  std::vector<std::string> width = {"image_width", "width", "ImageWidth"};
  std::vector<std::string> height = {"image_height", "height", "ImageHeight"};
};

// One camera from an OpenCV FileStorage file (XML or YAML). Translation is multiplied by
// `metres_per_unit` (0.001 for a file in millimetres). The rotation may be a Rodrigues vector or
// a 3x3 matrix. When the file has no image size, `fallback_size` is used (0x0: error).
Camera importOpenCvCamera(const std::string& path, const std::string& name,
                          double metres_per_unit, const CvCalibrationKeys& keys = {},
                          int fallback_width = 0, int fallback_height = 0);

// Writes one camera as an OpenCV FileStorage file (XML or YAML by extension), with keys
// camera_matrix, distortion_coefficients, Rotation (Rodrigues), Translation (in file units =
// metres / metres_per_unit), image_width, image_height.
void exportOpenCvCamera(const Camera& cam, const std::string& path, double metres_per_unit);

// The same rig expressed in a new world frame: every cam_from_world becomes
// cam_from_world * old_world_from_new_world, and the capture volume is replaced by the bounding
// box of its transformed corners (exact for rotations that permute axes). Image-space behaviour
// is unchanged: a point projects to the same pixel before and after, once it is transformed too.
// Throws mugen::Error when the transform is not rigid.
Rig transformRig(const Rig& rig, const Eigen::Isometry3d& new_world_from_old_world);

// The rotation taking a world whose up axis is `old_up` (e.g. +Y for glTF and many
// calibration tools, -Z for some) to mugen's +Z-up world, turning about the x axis when the two
// axes are opposite. Use with transformRig (and to turn points) on import.
Eigen::Isometry3d zUpFromUp(const Eigen::Vector3d& old_up);

}  // namespace mugen
