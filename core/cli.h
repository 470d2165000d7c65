// What every mugen program does around its work: turn errors into
// "mugen-<tool>: error: <where>: <why>" and a non-zero exit.
#pragma once

#include <functional>
#include <string>

namespace mugen {

// Runs `body`. mugen::Error and any other exception are printed as
// "mugen-<tool>: error: <where>: <why>" and give exit code 1.
int runMain(const std::string& tool, const std::function<int()>& body);

}  // namespace mugen
