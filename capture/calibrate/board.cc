#include "capture/calibrate/board.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/error.h"
#include "core/fileio.h"

namespace mugen::calib {

std::vector<Eigen::Vector3d> BoardSpec::objectPoints() const {
  std::vector<Eigen::Vector3d> pts;
  pts.reserve(cornerCount());
  for (int i = 0; i < cornerCount(); ++i) pts.push_back(corner(i));
  return pts;
}

Eigen::Vector3d BoardSpec::corner(int index) const {
  return {(index % cols) * square_m, (index / cols) * square_m, 0.0};
}

Eigen::AlignedBox2d BoardSpec::squaresExtent() const {
  return {Eigen::Vector2d(-square_m, -square_m), Eigen::Vector2d(cols * square_m, rows * square_m)};
}

Eigen::AlignedBox2d BoardSpec::extent() const {
  const Eigen::AlignedBox2d s = squaresExtent();
  const Eigen::Vector2d m(margin_m, margin_m);
  return {s.min() - m, s.max() + m};
}

Eigen::Isometry3d BoardSpec::worldFromFloorBoard() const {
  // Face up: board z (into the board) points down, board y turns to -Y so that the frame stays
  // right-handed.
  Eigen::Isometry3d w = Eigen::Isometry3d::Identity();
  w.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal();
  const double xc = (cols - 1) * square_m / 2, yc = (rows - 1) * square_m / 2;
  w.translation() = Eigen::Vector3d(-xc, yc, thickness_m);
  return w;
}

std::string BoardSpec::text() const {
  std::ostringstream os;
  os << "checker:" << cols << "x" << rows << ":" << square_m << ":margin=" << margin_m;
  if (thickness_m != 0) os << ":thickness=" << thickness_m;
  return os.str();
}

nlohmann::json BoardSpec::toJson() const {
  return {{"type", "checker"},  {"cols", cols},         {"rows", rows},
          {"square_m", square_m}, {"margin_m", margin_m}, {"thickness_m", thickness_m}};
}

void BoardSpec::validate(const std::string& where) const {
  MUGEN_CHECK(cols >= 3 && rows >= 3 && cols <= 200 && rows <= 200, where,
              "board of " << cols << "x" << rows << " inner corners: needs 3..200 each way");
  MUGEN_CHECK(cols != rows && (cols + rows) % 2 == 1, where,
              "board of " << cols << "x" << rows
                          << " inner corners is symmetric: one count must be even and the other "
                             "odd (e.g. 9x6), or cameras cannot agree which corner is first");
  MUGEN_CHECK(std::isfinite(square_m) && square_m > 0 && square_m < 10, where,
              "square size " << square_m << " m must be in (0, 10)");
  MUGEN_CHECK(std::isfinite(margin_m) && margin_m >= 0 && margin_m < 10, where,
              "margin " << margin_m << " m must be in [0, 10)");
  MUGEN_CHECK(std::isfinite(thickness_m) && thickness_m >= 0 && thickness_m < 1, where,
              "thickness " << thickness_m << " m must be in [0, 1)");
}

namespace {

double parseMetres(const std::string& text, const std::string& where, const char* what) {
  size_t used = 0;
  double v = 0;
  try {
    v = std::stod(text, &used);
  } catch (...) {
    used = 0;
  }
  MUGEN_CHECK(used == text.size() && used > 0, where,
              what << " '" << text << "' is not a number (metres)");
  return v;
}

}  // namespace

BoardSpec boardSpecFromJson(const nlohmann::json& j, const std::string& where) {
  MUGEN_CHECK(j.is_object(), where, "expected a JSON object describing the board");
  const std::string type = j.value("type", std::string("checker"));
  MUGEN_CHECK(type == "checker", where, "board type '" << type << "': only \"checker\" is known");
  BoardSpec b;
  try {
    b.cols = j.at("cols").get<int>();
    b.rows = j.at("rows").get<int>();
    b.square_m = j.at("square_m").get<double>();
    b.margin_m = j.value("margin_m", b.square_m);
    b.thickness_m = j.value("thickness_m", 0.0);
  } catch (const nlohmann::json::exception& e) {
    throw Error(where, std::string("board JSON: ") + e.what() +
                           " (needs cols, rows, square_m; optional margin_m, thickness_m)");
  }
  b.validate(where);
  return b;
}

BoardSpec parseBoardSpec(const std::string& spec) {
  const std::string where = "board spec '" + spec + "'";
  if (spec.size() > 5 && spec.substr(spec.size() - 5) == ".json")
    return boardSpecFromJson(readJsonFile(spec), spec);
  // checker:COLSxROWS:SQUARE[:key=value]...
  std::vector<std::string> parts;
  std::string cur;
  for (char ch : spec) {
    if (ch == ':') {
      parts.push_back(cur);
      cur.clear();
    } else {
      cur += ch;
    }
  }
  parts.push_back(cur);
  MUGEN_CHECK(parts.size() >= 3 && parts[0] == "checker", where,
              "expected checker:COLSxROWS:SQUARE_M[:margin=M][:thickness=M] (inner corners, "
              "metres) or a .json file");
  BoardSpec b;
  {
    int c = 0, r = 0;
    char x = 0, extra = 0;
    MUGEN_CHECK(std::sscanf(parts[1].c_str(), "%d%c%d%c", &c, &x, &r, &extra) == 3 && x == 'x',
                where, "'" << parts[1] << "' is not COLSxROWS (inner corners, e.g. 9x6)");
    b.cols = c;
    b.rows = r;
  }
  b.square_m = parseMetres(parts[2], where, "square size");
  b.margin_m = b.square_m;
  for (size_t i = 3; i < parts.size(); ++i) {
    const size_t eq = parts[i].find('=');
    MUGEN_CHECK(eq != std::string::npos, where, "'" << parts[i] << "' is not key=value");
    const std::string key = parts[i].substr(0, eq), value = parts[i].substr(eq + 1);
    if (key == "margin")
      b.margin_m = parseMetres(value, where, "margin");
    else if (key == "thickness")
      b.thickness_m = parseMetres(value, where, "thickness");
    else
      throw Error(where, "unknown key '" + key + "' (margin, thickness)");
  }
  b.validate(where);
  return b;
}

}  // namespace mugen::calib
