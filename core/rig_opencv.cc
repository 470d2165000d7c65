// One camera from / to an OpenCV FileStorage calibration file (XML or YAML), see
// docs/formats.md.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <regex>
#include <sstream>

#include "core/camera_cv.h"
#include "core/camera_cv_detail.h"
#include "core/error.h"
#include "core/fileio.h"
#include "core/rig.h"

namespace mugen {

namespace {

std::string aliasList(const std::vector<std::string>& keys) {
  std::string s;
  for (const auto& k : keys) s += (s.empty() ? "" : ", ") + k;
  return s;
}

// The first alias present at the top level; throws naming all aliases when none is.
cv::FileNode findKey(const cv::FileStorage& fs, const std::vector<std::string>& aliases,
                     const std::string& path, const char* what, std::string* found,
                     bool required = true) {
  for (const auto& k : aliases) {
    cv::FileNode n = fs[k];
    if (!n.empty() && !n.isNone()) {
      *found = k;
      return n;
    }
  }
  MUGEN_CHECK(!required, path,
              "missing " << what << ": none of the keys " << aliasList(aliases)
                         << " is present");
  return {};
}

// A matrix node (!!opencv-matrix / <... type_id="opencv-matrix">) or a plain sequence of numbers
// (read as a column), which some tools write for vectors.
cv::Mat readMatrix(const cv::FileNode& n, const std::string& path, const std::string& key) {
  cv::Mat m;
  if (n.isSeq()) {
    std::vector<double> v;
    for (const auto& e : n) {
      MUGEN_CHECK(e.isReal() || e.isInt(), path,
                  "key " << key << ": expected a sequence of numbers");
      v.push_back(e.real());
    }
    MUGEN_CHECK(!v.empty(), path, "key " << key << ": empty sequence");
    return cv::Mat(v, true);
  }
  MUGEN_CHECK(n.isMap(), path, "key " << key << ": expected a matrix, got a scalar or string");
  // Check the header before OpenCV allocates rows x cols: a corrupted "rows: 3" can ask for
  // gigabytes. Calibration matrices are at most 14 elements per side.
  const cv::FileNode rows = n["rows"], cols = n["cols"], dt = n["dt"], data = n["data"];
  MUGEN_CHECK(rows.isInt() && cols.isInt() && dt.isString() && data.isSeq(), path,
              "key " << key << ": not a complete opencv-matrix (needs integer rows and cols, dt "
                               "and a data sequence)");
  const int r = static_cast<int>(rows), c = static_cast<int>(cols);
  MUGEN_CHECK(r >= 1 && r <= 14 && c >= 1 && c <= 14, path,
              "key " << key << ": " << r << "x" << c << " is not a calibration matrix size");
  const std::string type = static_cast<std::string>(dt);
  MUGEN_CHECK(type.size() == 1 && std::string("ucwsifd").find(type[0]) != std::string::npos,
              path, "key " << key << ": dt '" << type << "' is not a single-channel number type");
  MUGEN_CHECK(data.size() == static_cast<size_t>(r) * c, path,
              "key " << key << ": " << r << "x" << c << " needs " << r * c << " data values (rows*cols), has "
                     << data.size());
  try {
    n >> m;
  } catch (const cv::Exception& e) {
    throw Error(path, "key " + key +
                          ": not a complete opencv-matrix (it needs rows, cols, dt and rows*cols "
                          "data values; OpenCV: " + e.err + ")");
  }
  MUGEN_CHECK(!m.empty(), path,
              "key " << key << ": not a complete opencv-matrix (missing rows, cols, dt or data)");
  return m;
}

int readSize(const cv::FileNode& n, const std::string& path, const std::string& key) {
  MUGEN_CHECK(n.isInt() || n.isReal(), path, "key " << key << ": expected an integer");
  const double v = n.real();
  MUGEN_CHECK(std::isfinite(v) && v == std::floor(v) && v > 0 && v < (1 << 20), path,
              "key " << key << ": expected a positive integer, got " << v);
  return static_cast<int>(v);
}

// OpenCV 4.6 reports a parse error with the parser function in `err` and "(LINE): reason" in
// `func`; other versions differ, so fall back to whatever text there is.
[[noreturn]] void throwParseError(const std::string& path, const cv::Exception& e) {
  static const std::regex kLineReason(R"(^\((\d+)\): (.*)$)");
  std::smatch m;
  if (std::regex_match(e.func, m, kLineReason))
    throw Error(path + ":" + m[1].str(),
                "malformed or truncated OpenCV FileStorage file (XML or YAML): " + m[2].str());
  throw Error(path, "malformed or truncated OpenCV FileStorage file (XML or YAML): " + e.err +
                        (e.func.empty() ? "" : " (" + e.func + ")"));
}

}  // namespace

Camera importOpenCvCamera(const std::string& path, const std::string& name,
                          double metres_per_unit, const CvCalibrationKeys& keys,
                          int fallback_width, int fallback_height) {
  MUGEN_CHECK(std::isfinite(metres_per_unit) && metres_per_unit > 0, path,
              "metres_per_unit must be positive (got " << metres_per_unit << ")");
  // Read it ourselves first: a missing file and an empty file get a plain message rather than
  // OpenCV's.
  const std::string text = readFileText(path);
  const size_t first = text.find_first_not_of(" \t\r\n");
  MUGEN_CHECK(first != std::string::npos, path, "empty file");
  // OpenCV 4.6's XML parser reads past the end of its buffer when the text stops (or has a NUL)
  // right after an attribute's '=': it crashes on exactly the truncated files we must report.
  // Neither can occur in a complete text file, so catch both before OpenCV sees the text.
  const size_t nul = text.find('\0');
  MUGEN_CHECK(nul == std::string::npos, atOffset(path, nul),
              "NUL byte: a binary or corrupted file, not OpenCV XML or YAML");
  if (text[first] == '<') {
    static const std::string kClose = "</opencv_storage>";
    const size_t last = text.find_last_not_of(" \t\r\n");
    MUGEN_CHECK(last + 1 >= kClose.size() &&
                    text.compare(last + 1 - kClose.size(), kClose.size(), kClose) == 0,
                atOffset(path, last + 1),
                "truncated XML: the file does not end with " << kClose);
  }

  if (text[first] != '<') {
    // OpenCV 4.6's YAML parser loops forever on text after a document marker ("--- &a", "---x"):
    // refused here. OpenCV itself writes the marker alone on its line.
    for (size_t at = text.find("---"); at != std::string::npos; at = text.find("---", at + 3)) {
      if (at != 0 && text[at - 1] != '\n') continue;
      const size_t eol = std::min(text.find('\n', at), text.size());
      const size_t rest = text.find_first_not_of(" \t\r-", at + 3);
      MUGEN_CHECK(rest == std::string::npos || rest >= eol, atOffset(path, rest),
                  "text after the YAML document marker \"---\" on its line");
    }
  }
  cv::FileStorage fs;
  try {
    fs.open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
  } catch (const cv::Exception& e) {
    throwParseError(path, e);
  } catch (const std::exception& e) {
    // OpenCV's parser lets std::length_error and std::bad_alloc through on absurd sizes.
    throw Error(path, std::string("malformed OpenCV FileStorage file (XML or YAML): ") + e.what());
  }
  MUGEN_CHECK(fs.isOpened(), path, "not a readable OpenCV FileStorage file (XML or YAML)");

  try {
    std::string k_key, d_key, r_key, t_key, w_key, h_key;
    const cv::Mat k = readMatrix(findKey(fs, keys.camera_matrix, path, "camera matrix", &k_key),
                                 path, k_key);
    const cv::Mat d = readMatrix(
        findKey(fs, keys.distortion, path, "distortion coefficients", &d_key), path, d_key);
    const cv::Mat r =
        readMatrix(findKey(fs, keys.rotation, path, "rotation", &r_key), path, r_key);
    cv::Mat t = readMatrix(findKey(fs, keys.translation, path, "translation", &t_key), path, t_key);

    cv::FileNode wn = findKey(fs, keys.width, path, "image width", &w_key, false);
    cv::FileNode hn = findKey(fs, keys.height, path, "image height", &h_key, false);
    cv::Size size(fallback_width, fallback_height);
    if (!wn.empty()) size.width = readSize(wn, path, w_key);
    if (!hn.empty()) size.height = readSize(hn, path, h_key);
    MUGEN_CHECK(size.width > 0, path,
                "missing image width: none of the keys " << aliasList(keys.width)
                                                         << " is present and no size was given");
    MUGEN_CHECK(size.height > 0, path,
                "missing image height: none of the keys "
                    << aliasList(keys.height) << " is present and no size was given");

    cv::Mat t_m;
    t.convertTo(t_m, CV_64F, metres_per_unit);
    detail::CvFieldNames fields{"key " + k_key, "key " + d_key, "key " + r_key, "key " + t_key};
    return detail::cameraFromCvFields(name, size, k, d, r, t_m, path, fields);
  } catch (const Error&) {
    throw;
  } catch (const cv::Exception& e) {
    throw Error(path, "OpenCV could not read the calibration: " + e.err);
  } catch (const std::exception& e) {
    throw Error(path, std::string("OpenCV could not read the calibration: ") + e.what());
  }
}

void exportOpenCvCamera(const Camera& cam, const std::string& path, double metres_per_unit) {
  MUGEN_CHECK(std::isfinite(metres_per_unit) && metres_per_unit > 0, path,
              "metres_per_unit must be positive (got " << metres_per_unit << ")");
  cam.validate(path);
  const std::string ext = std::filesystem::path(path).extension().string();
  int format;
  if (ext == ".xml")
    format = cv::FileStorage::FORMAT_XML;
  else if (ext == ".yml" || ext == ".yaml")
    format = cv::FileStorage::FORMAT_YAML;
  else
    throw Error(path, "unknown extension '" + ext + "': use .xml, .yml or .yaml");

  cv::FileStorage fs(".", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | format);
  fs << "camera_name" << cam.name;
  fs << "image_width" << cam.width;
  fs << "image_height" << cam.height;
  fs << "camera_matrix" << cameraMatrixCv(cam);
  fs << "distortion_coefficients" << distCoeffsCv(cam).reshape(1, 5);
  fs << "Rotation" << rvecCv(cam);
  fs << "Translation" << cv::Mat(tvecCv(cam) / metres_per_unit);
  fs << "metres_per_unit" << metres_per_unit;
  writeFileAtomic(path, fs.releaseAndGetString());
}

}  // namespace mugen
