// Typed field access for mugen's JSON files: every defect names the file and the JSON path
// ("cameras[2].cam_from_world.rotation[1]") with why.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/error.h"

namespace mugen {

class JsonFields {
  using json = nlohmann::json;

 public:
  explicit JsonFields(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void fail(const std::string& field, const std::string& why) const {
    throw Error(file_, field + ": " + why);
  }

  const json& member(const json& obj, const std::string& path, const char* key) const {
    if (!obj.is_object()) fail(path, std::string("expected an object, got ") + obj.type_name());
    auto it = obj.find(key);
    if (it == obj.end()) fail(join(path, key), "missing");
    return *it;
  }

  double number(const json& obj, const std::string& path, const char* key) const {
    const json& v = member(obj, path, key);
    if (!v.is_number())
      fail(join(path, key), std::string("expected a number, got ") + v.type_name());
    const double d = v.get<double>();
    if (!std::isfinite(d)) fail(join(path, key), "not a finite number");
    return d;
  }

  int integer(const json& obj, const std::string& path, const char* key) const {
    const json& v = member(obj, path, key);
    if (!v.is_number_integer())
      fail(join(path, key), std::string("expected an integer, got ") + v.dump());
    const auto i = v.get<long long>();
    if (i < 0 || i > 1 << 20) fail(join(path, key), "out of range: " + std::to_string(i));
    return static_cast<int>(i);
  }

  std::string string(const json& obj, const std::string& path, const char* key) const {
    const json& v = member(obj, path, key);
    if (!v.is_string())
      fail(join(path, key), std::string("expected a string, got ") + v.type_name());
    return v.get<std::string>();
  }

  // A JSON array of exactly n finite numbers.
  std::vector<double> numbers(const json& v, const std::string& path, size_t n) const {
    if (!v.is_array()) fail(path, std::string("expected an array, got ") + v.type_name());
    if (v.size() != n)
      fail(path, "expected " + std::to_string(n) + " values, got " + std::to_string(v.size()));
    std::vector<double> out;
    for (size_t i = 0; i < n; ++i) {
      const std::string p = path + "[" + std::to_string(i) + "]";
      if (!v[i].is_number()) fail(p, std::string("expected a number, got ") + v[i].type_name());
      out.push_back(v[i].get<double>());
      if (!std::isfinite(out.back())) fail(p, "not a finite number");
    }
    return out;
  }

  Eigen::Vector3d vec3(const nlohmann::json& v, const std::string& path) const {
    const auto n = numbers(v, path, 3);
    return {n[0], n[1], n[2]};
  }

  static std::string join(const std::string& path, const char* key) {
    return path.empty() ? key : path + "." + key;
  }

 private:
  std::string file_;
};

// A JSON array of three numbers; errors name `where` ("expected an array of 3 numbers", "element 1
// is not a number").
inline Eigen::Vector3d vec3FromJson(const nlohmann::json& j, const std::string& where) {
  MUGEN_CHECK(j.is_array() && j.size() == 3, where, "expected an array of 3 numbers");
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) {
    MUGEN_CHECK(j[i].is_number(), where, "element " << i << " is not a number");
    v[i] = j[i].get<double>();
  }
  return v;
}

}  // namespace mugen
