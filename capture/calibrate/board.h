// The calibration board: a planar checkerboard, described by a SPEC string or a JSON file
// (docs/calibration.md). Board frame: origin at the first inner corner, x along a row of inner
// corners, y down the columns, z = x cross y, pointing into the board away from its printed face.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace mugen::calib {

struct BoardSpec {
  int cols = 0;            // inner corners along a row (board x)
  int rows = 0;            // inner corners down a column (board y)
  double square_m = 0;     // edge of one square, metres
  double margin_m = 0;     // plain white border around the squares (detection wants >= 1 square)
  double thickness_m = 0;  // printed face above the floor when the board lies on it

  int cornerCount() const { return cols * rows; }
  // Inner corner (c, r), index r * cols + c, at (c * square, r * square, 0).
  std::vector<Eigen::Vector3d> objectPoints() const;
  Eigen::Vector3d corner(int index) const;
  // Square (i, j) spans [i, i+1] x [j, j+1] squares, i in [-1, cols-1], j in [-1, rows-1].
  // Square (-1, -1), diagonally outside corner 0, is black: (i + j) even is black.
  static bool squareIsBlack(int i, int j) { return ((i + j) & 1) == 0; }
  // The printed area (squares and margin) in board coordinates, x then y.
  Eigen::AlignedBox2d extent() const;
  Eigen::AlignedBox2d squaresExtent() const;

  // The calibrated world when the board lies face up on the floor: origin at the centre of the
  // inner corners on the floor, +X along the rows, +Z up. world_from_board for that pose.
  Eigen::Isometry3d worldFromFloorBoard() const;

  std::string text() const;  // the inline SPEC form
  nlohmann::json toJson() const;
  // Throws mugen::Error naming `where` when the board is unusable: fewer than 3x3 corners,
  // cols + rows not odd (a symmetric board has two readings, and cameras would disagree on which
  // corner is first), a non-positive square, a negative margin or thickness.
  void validate(const std::string& where) const;
};

// SPEC: "checker:COLSxROWS:SQUARE_M[:margin=M][:thickness=M]" (inner corners, metres), or a path
// to a .json file {"type":"checker","cols":9,"rows":6,"square_m":0.1,"margin_m":0.1,
// "thickness_m":0}. The margin defaults to one square. Throws mugen::Error naming the spec.
BoardSpec parseBoardSpec(const std::string& spec);
BoardSpec boardSpecFromJson(const nlohmann::json& j, const std::string& where);

}  // namespace mugen::calib
