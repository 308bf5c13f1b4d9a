// relalt/uncertainty_types.hpp — the layouts and structs of uncertainty.hpp, without its functions:
// the input noise (NoiseModel), the Jacobian's index layouts and the results with covariance.
// What a header that only passes them around includes (filter, shape, pipeline): the functions'
// Jacobian code is most of the compile time of a translation unit that includes uncertainty.hpp.
//
// Frames (docs/design.md, Conventions): NED local; camera OpenCV axes; C_cv maps NED components to
// camera components. Model (paper Eqs. 2–8, 15; uncertainty.hpp): inputs z (11, InputIndex)
//   [u1 v1 | u2 v2 | δθ_N δθ_E δθ_D | l | p_c,N p_c,E p_c,D],
// outputs y (12, OutputIndex)  [h | λ1 λ2 | P_N P_E P_D | Q_N Q_E Q_D | c_N c_E c_D],
// Σ_y = J_y_z · Σ_z · J_y_zᵀ with Σ_z block-diagonal from NoiseModel.
#pragma once

#include <Eigen/Core>
#include <limits>

#include "relalt/localization.hpp"

namespace relalt {

using Mat2 = Eigen::Matrix2d;
using Mat6 = Eigen::Matrix<double, 6, 6>;

/// Column offsets of the inputs z in J_y_z.
struct InputIndex {
  static constexpr int pixel1 = 0;    ///< u1, v1 [px]
  static constexpr int pixel2 = 2;    ///< u2, v2 [px]
  static constexpr int attitude = 4;  ///< δθ, NED axes [rad]
  static constexpr int length = 7;    ///< l [m]
  static constexpr int camera = 8;    ///< p_c, NED [m]
  static constexpr int size = 11;
};

/// Row offsets of the outputs y in J_y_z and in EstimateWithCovariance::output_cov.
struct OutputIndex {
  static constexpr int altitude = 0;  ///< h [m]
  static constexpr int depths = 1;    ///< λ1, λ2 [m]
  static constexpr int point1 = 3;    ///< P, NED [m]
  static constexpr int point2 = 6;    ///< Q, NED [m]
  static constexpr int centroid = 9;  ///< (P + Q)/2, NED [m]
  static constexpr int size = 12;
};

using InputCov = Eigen::Matrix<double, InputIndex::size, InputIndex::size>;
using OutputCov = Eigen::Matrix<double, OutputIndex::size, OutputIndex::size>;
using JacobianYZ = Eigen::Matrix<double, OutputIndex::size, InputIndex::size>;

/// Noise of the estimator's inputs. Defaults: no noise (every covariance zero).
struct NoiseModel {
  Mat2 pixel1_cov = Mat2::Zero();    ///< covariance of (u1, v1) [px²]
  Mat2 pixel2_cov = Mat2::Zero();    ///< covariance of (u2, v2) [px²]
  Mat3 attitude_cov = Mat3::Zero();  ///< covariance of δθ (NED axes, see header) [rad²]
  double length_sigma = 0.0;         ///< σ of the target length l [m]
  Mat3 camera_cov = Mat3::Zero();    ///< covariance of the camera centre p_c (NED) [m²]

  /// Both pixels with independent σ_u, σ_v [px] (σ_v defaults to σ_u).
  static NoiseModel pixels(double sigma_u, double sigma_v = -1.0) noexcept {
    NoiseModel m;
    if (sigma_v < 0.0) sigma_v = sigma_u;
    m.pixel1_cov = Eigen::Vector2d(sigma_u * sigma_u, sigma_v * sigma_v).asDiagonal();
    m.pixel2_cov = m.pixel1_cov;
    return m;
  }

  /// Σ_z, the block-diagonal 11×11 input covariance.
  InputCov input_cov() const noexcept {
    InputCov S = InputCov::Zero();
    S.block<2, 2>(InputIndex::pixel1, InputIndex::pixel1) = pixel1_cov;
    S.block<2, 2>(InputIndex::pixel2, InputIndex::pixel2) = pixel2_cov;
    S.block<3, 3>(InputIndex::attitude, InputIndex::attitude) = attitude_cov;
    S(InputIndex::length, InputIndex::length) = length_sigma * length_sigma;
    S.block<3, 3>(InputIndex::camera, InputIndex::camera) = camera_cov;
    return S;
  }
};

/// estimate() together with J_y_z, the Jacobian of the outputs y with respect to the inputs z
/// (layouts: OutputIndex, InputIndex). J_y_z is NaN when status != ok.
struct EstimateJacobian : Estimate {
  JacobianYZ J_y_z = JacobianYZ::Constant(std::numeric_limits<double>::quiet_NaN());
};

/// An Estimate with its first-order covariance. All covariances are NaN when status != ok; with
/// the default NoiseModel (no noise) they are exactly zero.
struct EstimateWithCovariance : EstimateJacobian {
  double altitude_sigma = std::numeric_limits<double>::quiet_NaN();  ///< σ_h [m]
  Mat2 depths_cov = Mat2::Constant(std::numeric_limits<double>::quiet_NaN());  ///< of (λ1, λ2) [m²]
  Mat6 points_cov = Mat6::Constant(std::numeric_limits<double>::quiet_NaN());  ///< of (P, Q) [m²]
  Mat3 centroid_cov = Mat3::Constant(std::numeric_limits<double>::quiet_NaN());  ///< [m²]
  OutputCov output_cov = OutputCov::Constant(std::numeric_limits<double>::quiet_NaN());  ///< Σ_y
};

}  // namespace relalt
