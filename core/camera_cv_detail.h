// Internal to core/: cameraFromCv with the field names the caller's file uses, so that an
// importer's error names the key the user wrote ("camera_matrix", "K", ...).
#pragma once

#include <string>

#include "core/camera_cv.h"

namespace mugen::detail {

struct CvFieldNames {
  std::string camera_matrix = "camera matrix";
  std::string distortion = "distortion coefficients";
  std::string rotation = "rotation";
  std::string translation = "translation";
};

Camera cameraFromCvFields(const std::string& name, cv::Size size, const cv::Mat& camera_matrix,
                          const cv::Mat& dist, const cv::Mat& rotation,
                          const cv::Mat& translation, const std::string& where,
                          const CvFieldNames& fields);

}  // namespace mugen::detail
