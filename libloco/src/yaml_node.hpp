#pragma once
// A YAML map read with the file's position in every message (the step files, the robot
// configurations): unknown keys, missing ones and values of the wrong kind are named.

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <cmath>
#include <map>
#include <set>
#include <string>

#include "gridwalk/core/error.hpp"

namespace gridwalk::loco::detail {

class Node {
 public:
  Node(const YAML::Node& n, std::string where, const std::set<std::string>& known)
      : n_(n), where_(std::move(where)) {
    if (!n.IsMap()) throw InputError(where_ + " (expected a map of keys)");
    for (const auto& kv : n) {
      const std::string key = kv.first.as<std::string>();
      if (!known.count(key)) throw InputError(where_ + "." + key + ": unknown key");
    }
  }
  bool has(const std::string& key) const { return static_cast<bool>(n_[key]); }
  double number(const std::string& key) const {
    const YAML::Node v = n_[key];
    if (!v) throw InputError(where_ + "." + key + ": missing");
    double d;
    try {
      d = v.as<double>();
    } catch (const YAML::Exception&) {
      throw InputError(where_ + "." + key + " = " + v.Scalar() + " (expected a number)");
    }
    if (!std::isfinite(d))
      throw InputError(where_ + "." + key + " = " + v.Scalar() + " (expected a finite number)");
    return d;
  }
  double number_or(const std::string& key, double fallback) const {
    return has(key) ? number(key) : fallback;
  }
  double positive(const std::string& key, double fallback, bool allow_zero = false) const {
    const double v = number_or(key, fallback);
    if (allow_zero ? v < 0 : !(v > 0)) {
      throw InputError(where_ + "." + key + " = " + format_number(v) + " (expected " +
                       (allow_zero ? ">= 0" : "> 0") + ")");
    }
    return v;
  }
  Eigen::Vector3d vector3(const std::string& key, const char* form = "[x, y, yaw]") const {
    const YAML::Node v = n_[key];
    if (!v) throw InputError(where_ + "." + key + ": missing");
    if (!v.IsSequence() || v.size() != 3)
      throw InputError(where_ + "." + key + " (expected " + form + ")");
    Eigen::Vector3d out;
    for (int i = 0; i < 3; ++i) {
      try {
        out[i] = v[i].as<double>();
      } catch (const YAML::Exception&) {
        throw InputError(where_ + "." + key + "[" + std::to_string(i) + "] = " + v[i].Scalar() +
                         " (expected a number)");
      }
      if (!std::isfinite(out[i]))
        throw InputError(where_ + "." + key + "[" + std::to_string(i) + "] is not finite");
    }
    return out;
  }
  std::map<std::string, double> joints(const std::string& key) const {
    std::map<std::string, double> out;
    const YAML::Node v = n_[key];
    if (!v) return out;
    if (!v.IsMap()) throw InputError(where_ + "." + key + " (expected a map of joint: angle)");
    for (const auto& kv : v) {
      const std::string name = kv.first.as<std::string>();
      double a;
      try {
        a = kv.second.as<double>();
      } catch (const YAML::Exception&) {
        throw InputError(where_ + "." + key + "." + name + " = " + kv.second.Scalar() +
                         " (expected an angle in rad)");
      }
      if (!std::isfinite(a)) throw InputError(where_ + "." + key + "." + name + " is not finite");
      out[name] = a;
    }
    return out;
  }
  const YAML::Node& yaml() const { return n_; }
  const std::string& where() const { return where_; }

 private:
  YAML::Node n_;
  std::string where_;
};

}  // namespace gridwalk::loco::detail
