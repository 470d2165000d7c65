// Names for a skeleton's parts, and the part nearest a point. A part's own label wins; an
// unlabelled skeleton is named by geometry (docs/input.md, "Body parts"):
//   - the endpoint parts (those ending at an endpoint node) are the limbs and the head;
//   - the one whose endpoint is highest is "head", the lowest two are the legs, the remaining
//     two the arms;
//   - left/right: the side of the endpoint relative to the performer's facing (config,
//     content coordinates, +Z up): right = facing x up; the one further right is "right_...";
//   - other endpoint parts are "limb<i>", the rest (junction to junction) "torso".
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/skeleton.h"

namespace mugen::runtime::touch {

std::vector<std::string> bodyPartNames(const Skeleton& s, const Eigen::Vector3d& facing);

// Index of the part whose polyline passes nearest p (-1 for a skeleton without points).
int nearestPart(const Skeleton& s, const Eigen::Vector3d& p, double* distance = nullptr);

}  // namespace mugen::runtime::touch
