#include "core/camera_cv.h"

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <sstream>

#include "core/camera_cv_detail.h"
#include "core/error.h"

namespace mugen {

cv::Mat cameraMatrixCv(const Camera& cam) {
  return (cv::Mat_<double>(3, 3) << cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1);
}

cv::Mat distCoeffsCv(const Camera& cam) {
  const Distortion& d = cam.distortion;
  return (cv::Mat_<double>(1, 5) << d.k1, d.k2, d.p1, d.p2, d.k3);
}

cv::Mat rvecCv(const Camera& cam) {
  const Eigen::Matrix3d r = cam.cam_from_world.linear();
  cv::Mat rm(3, 3, CV_64F);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) rm.at<double>(i, j) = r(i, j);
  cv::Mat rvec;
  cv::Rodrigues(rm, rvec);
  return rvec;
}

cv::Mat tvecCv(const Camera& cam) {
  const Eigen::Vector3d t = cam.cam_from_world.translation();
  return (cv::Mat_<double>(3, 1) << t.x(), t.y(), t.z());
}

namespace detail {

namespace {

// Any numeric single-channel matrix as CV_64F; the field name goes into the error.
cv::Mat asDouble(const cv::Mat& m, const std::string& where, const std::string& field) {
  MUGEN_CHECK(!m.empty(), where, field << ": missing or empty matrix");
  MUGEN_CHECK(m.channels() == 1, where,
              field << ": expected a single-channel matrix, got " << m.channels()
                    << " channels");
  cv::Mat d;
  m.convertTo(d, CV_64F);
  for (int i = 0; i < d.rows; ++i)
    for (int j = 0; j < d.cols; ++j)
      MUGEN_CHECK(std::isfinite(d.at<double>(i, j)), where,
                  field << ": element (" << i << "," << j << ") is not a finite number");
  return d;
}

}  // namespace

Camera cameraFromCvFields(const std::string& name, cv::Size size, const cv::Mat& camera_matrix,
                          const cv::Mat& dist, const cv::Mat& rotation,
                          const cv::Mat& translation, const std::string& where,
                          const CvFieldNames& f) {
  Camera cam;
  cam.name = name;
  cam.width = size.width;
  cam.height = size.height;

  const cv::Mat k = asDouble(camera_matrix, where, f.camera_matrix);
  MUGEN_CHECK(k.rows == 3 && k.cols == 3, where,
              f.camera_matrix << ": expected 3x3, got " << k.rows << "x" << k.cols);
  MUGEN_CHECK(k.at<double>(1, 0) == 0 && k.at<double>(2, 0) == 0 && k.at<double>(2, 1) == 0 &&
                  k.at<double>(2, 2) == 1,
              where, f.camera_matrix << ": not a pinhole camera matrix (last row must be 0 0 1)");
  // A skewed pixel grid does not exist in real sensors; accepting it silently would drop it.
  MUGEN_CHECK(std::abs(k.at<double>(0, 1)) < 1e-9 * std::abs(k.at<double>(0, 0)) + 1e-12, where,
              f.camera_matrix << ": non-zero skew " << k.at<double>(0, 1) << " is not supported");
  cam.fx = k.at<double>(0, 0);
  cam.fy = k.at<double>(1, 1);
  cam.cx = k.at<double>(0, 2);
  cam.cy = k.at<double>(1, 2);

  if (!dist.empty()) {
    const cv::Mat d = asDouble(dist, where, f.distortion);
    MUGEN_CHECK(d.rows == 1 || d.cols == 1, where,
                f.distortion << ": expected a vector, got " << d.rows << "x" << d.cols);
    const int n = static_cast<int>(d.total());
    MUGEN_CHECK(n == 4 || n == 5 || n == 8 || n == 12 || n == 14, where,
                f.distortion << ": expected 4, 5, 8, 12 or 14 coefficients, got " << n);
    const double* c = d.ptr<double>();
    for (int i = 5; i < n; ++i)
      MUGEN_CHECK(c[i] == 0, where,
                  f.distortion << ": coefficient " << i
                               << " is non-zero; only the 5-coefficient model (k1 k2 p1 p2 k3) "
                                  "is supported");
    cam.distortion = {c[0], c[1], c[2], c[3], n >= 5 ? c[4] : 0.0};
  }

  const cv::Mat r = asDouble(rotation, where, f.rotation);
  cv::Mat rm;
  if (r.total() == 3 && (r.rows == 1 || r.cols == 1)) {
    cv::Rodrigues(r.reshape(1, 3), rm);
  } else {
    MUGEN_CHECK(r.rows == 3 && r.cols == 3, where,
                f.rotation << ": expected a Rodrigues vector (3 values) or a 3x3 matrix, got "
                           << r.rows << "x" << r.cols);
    rm = r;
  }
  Eigen::Matrix3d R;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R(i, j) = rm.at<double>(i, j);
  const double det = R.determinant();
  MUGEN_CHECK(std::abs(det) > 1e-9, where, f.rotation << ": singular matrix (det " << det << ")");
  const double ortho = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  MUGEN_CHECK(ortho < 1e-6, where,
              f.rotation << ": not orthonormal (|R^T R - I| = " << ortho << ")");
  MUGEN_CHECK(det > 0, where, f.rotation << ": a reflection (det " << det << "), not a rotation");

  const cv::Mat t = asDouble(translation, where, f.translation);
  MUGEN_CHECK(t.total() == 3 && (t.rows == 1 || t.cols == 1), where,
              f.translation << ": expected 3 values, got " << t.rows << "x" << t.cols);
  const double* tp = t.ptr<double>();

  cam.cam_from_world.linear() = R;
  cam.cam_from_world.translation() = Eigen::Vector3d(tp[0], tp[1], tp[2]);
  cam.validate(where);
  return cam;
}

}  // namespace detail

Camera cameraFromCv(const std::string& name, cv::Size size, const cv::Mat& camera_matrix,
                    const cv::Mat& dist, const cv::Mat& rotation, const cv::Mat& translation,
                    const std::string& where) {
  return detail::cameraFromCvFields(name, size, camera_matrix, dist, rotation, translation, where,
                                    {});
}

}  // namespace mugen
