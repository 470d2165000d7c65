// Middlebury multi-view stereo calibration (`*_par.txt`), see docs/formats.md.
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <sstream>

#include "core/error.h"
#include "core/fileio.h"
#include "core/rig.h"

namespace mugen {

namespace {

constexpr int kTokensPerLine = 22;  // name, 9 of K, 9 of R, 3 of t
constexpr const char* kTokenNames[kTokensPerLine] = {
    "image name", "k11", "k12", "k13", "k21", "k22", "k23", "k31", "k32", "k33", "r11",
    "r12",        "r13", "r21", "r22", "r23", "r31", "r32", "r33", "t1",  "t2",  "t3"};

// Middlebury's rotations are printed to ~17 digits but not always exactly orthonormal; accept
// what rounding can explain and snap to the nearest rotation so the rig validates strictly.
constexpr double kRotationTolerance = 1e-5;

std::vector<std::string> splitWhitespace(const std::string& line) {
  std::istringstream is(line);
  std::vector<std::string> out;
  std::string tok;
  while (is >> tok) out.push_back(tok);
  return out;
}

std::string lineWhere(const std::string& path, size_t line) {
  return path + ":" + std::to_string(line);
}

double parseNumber(const std::string& tok, const std::string& where, const char* field) {
  const char* begin = tok.c_str();
  char* end = nullptr;
  const double v = std::strtod(begin, &end);
  MUGEN_CHECK(end != begin && *end == '\0', where,
              field << ": expected a number, got '" << tok << "'");
  MUGEN_CHECK(std::isfinite(v), where, field << ": not a finite number ('" << tok << "')");
  return v;
}

}  // namespace

Rig importMiddleburyPar(const std::string& path, int width, int height) {
  MUGEN_CHECK(width > 0 && height > 0, path,
              "image size must be given and positive (got " << width << "x" << height << ")");
  const std::string text = readFileText(path);
  std::vector<std::string> lines;
  {
    std::istringstream is(text);
    std::string l;
    while (std::getline(is, l)) lines.push_back(l);
  }
  // Skip blank lines but keep their numbers so errors point at the right line.
  size_t li = 0;
  auto nextLine = [&](std::vector<std::string>* toks) {
    while (li < lines.size()) {
      *toks = splitWhitespace(lines[li++]);
      if (!toks->empty()) return true;
    }
    return false;
  };

  std::vector<std::string> toks;
  MUGEN_CHECK(nextLine(&toks), path, "empty file: expected the image count on the first line");
  const std::string count_where = lineWhere(path, li);
  MUGEN_CHECK(toks.size() == 1, count_where,
              "image count: expected one integer on the first line, got " << toks.size()
                                                                          << " tokens");
  char* end = nullptr;
  const long count = std::strtol(toks[0].c_str(), &end, 10);
  MUGEN_CHECK(*end == '\0' && end != toks[0].c_str() && count > 0 && count < 100000, count_where,
              "image count: expected a positive integer, got '" << toks[0] << "'");

  Rig rig;
  rig.name = std::filesystem::path(path).stem().string();
  if (rig.name.size() > 4 && rig.name.ends_with("_par")) rig.name.resize(rig.name.size() - 4);

  for (long i = 0; i < count; ++i) {
    MUGEN_CHECK(nextLine(&toks), lineWhere(path, lines.size()),
                "truncated: the first line promises " << count << " images, found only " << i);
    const std::string where = lineWhere(path, li);
    MUGEN_CHECK(toks.size() == kTokensPerLine, where,
                "expected " << kTokensPerLine << " fields (name, K, R, t), got " << toks.size());
    double v[kTokensPerLine];
    for (int k = 1; k < kTokensPerLine; ++k) v[k] = parseNumber(toks[k], where, kTokenNames[k]);

    Camera cam;
    cam.name = std::filesystem::path(toks[0]).stem().string();
    MUGEN_CHECK(!cam.name.empty(), where, "image name: empty");
    cam.width = width;
    cam.height = height;
    MUGEN_CHECK(v[4] == 0 && v[7] == 0 && v[8] == 0 && v[9] != 0, where,
                "K: not an upper-triangular camera matrix (k21 k31 k32 must be 0, k33 non-zero)");
    // K is defined up to scale; Middlebury writes k33 = 1 but normalizing costs nothing.
    const double s = 1.0 / v[9];
    MUGEN_CHECK(std::abs(v[2]) <= 1e-9 * std::abs(v[1]), where,
                "k12: non-zero skew " << v[2] << " is not supported");
    cam.fx = v[1] * s;
    cam.cx = v[3] * s;
    cam.fy = v[5] * s;
    cam.cy = v[6] * s;
    MUGEN_CHECK(cam.fx > 0 && cam.fy > 0, where,
                "K: focal lengths must be positive (k11 " << v[1] << ", k22 " << v[5] << ")");

    Eigen::Matrix3d r;
    r << v[10], v[11], v[12], v[13], v[14], v[15], v[16], v[17], v[18];
    const double det = r.determinant();
    MUGEN_CHECK(std::abs(det) > 1e-9, where, "R: singular matrix (det " << det << ")");
    const double ortho = (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    MUGEN_CHECK(ortho < kRotationTolerance, where,
                "R: not orthonormal (|R^T R - I| = " << ortho << ")");
    MUGEN_CHECK(det > 0, where, "R: a reflection (det " << det << "), not a rotation");
    cam.cam_from_world.linear() = Eigen::Quaterniond(r).normalized().toRotationMatrix();
    cam.cam_from_world.translation() = Eigen::Vector3d(v[19], v[20], v[21]);
    cam.validate(where);
    MUGEN_CHECK(!rig.find(cam.name), where, "image name: duplicate '" << toks[0] << "'");
    rig.cameras.push_back(std::move(cam));
  }
  // A file cut inside the last number still has 22 fields; only the missing newline tells.
  MUGEN_CHECK(li < lines.size() || text.ends_with('\n'), lineWhere(path, li),
              "truncated: the last image line does not end with a newline");
  MUGEN_CHECK(!nextLine(&toks), lineWhere(path, li),
              "more image lines than the count on the first line (" << count << ")");
  rig.validate(path);
  return rig;
}

}  // namespace mugen
