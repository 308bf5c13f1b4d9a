// Internal to the simulator (src/sim/): constants and small helpers every part of it uses.
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

#include "relalt/sim.hpp"

namespace relalt::sim::detail {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

inline Mat3 rotation_from_vector(const Vec3& r) {
  const double a = r.norm();
  if (a < 1e-300) return Mat3::Identity();
  return Eigen::AngleAxisd(a, r / a).toRotationMatrix();
}

inline double wrap_pi(double a) { return std::remainder(a, 2.0 * kPi); }

[[noreturn]] inline void bad(const std::string& msg) { throw std::invalid_argument(msg); }

inline bool finite(const Vec3& v) { return v.allFinite(); }

}  // namespace relalt::sim::detail
