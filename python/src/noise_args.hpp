// Noise arguments shared by estimate() and estimate_shape(): covariances and σ values from
// numpy, with errors that name the argument.
#pragma once

#include <string>

#include "common.hpp"
#include "relalt/uncertainty.hpp"

namespace relalt::bind {

/// The N×N matrix at `data` (row-major), ValueError naming `name` unless it is a covariance.
template <int N>
Eigen::Matrix<double, N, N> covariance_arg(const char* name, const double* data) {
  Eigen::Matrix<double, N, N> C;
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j) C(i, j) = data[i * N + j];
  if (!is_covariance(C))
    throw py::value_error(std::string(name) + " must be a symmetric positive semi-definite covariance");
  return C;
}

/// A non-negative finite σ array, ValueError naming `name`.
void check_sigmas(const DArray& a, const char* name);

/// Σ_θ from σ of (roll, pitch, yaw[, azimuth, elevation]) `sigmas` at `angles` [rad]; ValueError
/// naming `name` or angles.
Mat3 attitude_cov_arg(py::handle sigmas, const char* name, py::handle angles);

/// A (3, 3) covariance argument (attitude_cov, camera_cov), errors naming `name`.
Mat3 cov3_arg(py::handle obj, const char* name);

/// Σ_θ from attitude_cov or angle_sigmas + angles (at most one of the two; None: not given).
/// *given is set when either is.
Mat3 attitude_noise_arg(py::handle attitude_cov, py::handle angle_sigmas, py::handle angles, bool* given);

}  // namespace relalt::bind
