// relalt/filter.hpp — constant-velocity Kalman filter of the target's NED position and velocity,
// and a random-walk filter of the ground elevation (the paper's future work: its raw velocity
// "errors are on the order of the velocities themselves", Fig. 9).
//
// Frames and units (docs/design.md, Conventions): NED local frame (x north, y east, z down); metres, seconds.
// Elevation is up (above the datum of the camera's absolute altitude).
//
// Target model (white-noise acceleration, per NED axis, state x = [p; v]):
//   x(t+Δ) = F x(t) + w,   F = [[I, Δ·I], [0, I]],
//   Q = q · [[Δ³/3·I, Δ²/2·I], [Δ²/2·I, Δ·I]]            (q = FilterOptions::accel_psd [m²/s³])
// Measurement: z = p + ν, ν ~ N(0, R), z the centroid of estimate_with_uncertainty() and R its
// centroid_cov (uncertainty.hpp). Innovation y = z − p, S = P_pp + R, NIS = yᵀS⁻¹y.
//   - NIS > gate (default χ²₃ at 99 % = 11.345): the measurement is rejected, the state is only
//     predicted to its time. After max_rejections consecutive rejections (default 5) the filter
//     re-initializes on that measurement (the target was lost or really jumped).
//   - No accepted measurement for longer than timeout: the state becomes invalid (predict()
//     returns Status::not_initialized) and the next measurement re-initializes it.
//   - Initialization: p = z, P_pp = R, v = 0, P_vv = initial_velocity_sigma²·I.
//   - Covariance update in Joseph form, symmetrized.
// Ground elevation (1-D random walk, g(t+Δ) = g(t) + w, Var w = ground_psd·Δ), measured as
// A_c − h (localization.hpp, ground_elevation()) with variance σ_A² + σ_h²; same gating
// (default χ²₁ at 99 % = 6.635), reset and timeout rules, independently of the target state.
//
// Time stamps may repeat (Δ = 0) but never decrease (Status::bad_time). update(), predict() and
// update_ground() are noexcept and allocate nothing.
#pragma once

#include <limits>

#include "relalt/uncertainty_types.hpp"

namespace relalt {

using Vec6 = Eigen::Matrix<double, 6, 1>;

struct FilterOptions {
  double accel_psd = 0.05;               ///< q, white-acceleration PSD per NED axis [m²/s³] (a gently manoeuvring ground vehicle)
  double initial_velocity_sigma = 3.0;   ///< σ of each velocity component at (re)initialization [m/s]
  double gate = 11.345;                  ///< NIS threshold for the centroid (χ²₃, 99 %)
  int max_rejections = 5;                ///< consecutive rejections that force a re-initialization
  double timeout = 2.0;                  ///< [s] without an accepted update → invalid
  double ground_psd = 0.05;              ///< ground-elevation random-walk PSD [m²/s]
  double ground_gate = 6.635;            ///< NIS threshold for the ground elevation (χ²₁, 99 %)

  /// Finite, q >= 0, σ_v0 > 0, gates > 0, max_rejections >= 1, timeout > 0, ground_psd >= 0.
  bool valid() const noexcept;
};

/// Outcome of one measurement.
struct FilterUpdate {
  /// ok (accepted or re-initialized), rejected_outlier, bad_time (earlier than the state),
  /// non_finite_input, bad_covariance (R not symmetric positive definite).
  Status status = Status::not_initialized;
  bool accepted = false;     ///< the measurement entered the state (true also on initialization)
  bool initialized = false;  ///< it (re)initialized the state: first fix, after a timeout or a run of rejections
  double nis = std::numeric_limits<double>::quiet_NaN();  ///< yᵀS⁻¹y (NaN when not gated: first fix, after a timeout)
  int rejections = 0;        ///< consecutive rejections after this measurement
};

class TargetFilter {
 public:
  explicit TargetFilter(const FilterOptions& options = {}) noexcept : opt_(options) {}

  const FilterOptions& options() const noexcept { return opt_; }

  /// Predict to time t and fuse the centroid z_ned with covariance R [m²].
  FilterUpdate update(double t, const Vec3& z_ned, const Mat3& R) noexcept;

  /// update(t, e.centroid_ned, e.centroid_cov); non_finite_input-like statuses of e pass through.
  FilterUpdate update(double t, const EstimateWithCovariance& e) noexcept;

  /// Propagate the target state to t without a measurement. Status::not_initialized when the
  /// state is invalid (never set, reset, or t is past the timeout, which invalidates it),
  /// Status::bad_time when t is earlier than the state's time.
  Status predict(double t) noexcept;

  /// Fuse a ground-elevation measurement [m, up] with variance [m²].
  FilterUpdate update_ground(double t, double elevation, double variance) noexcept;

  /// Ground elevation from an estimate and the camera's absolute altitude A_c [m, up] with σ_A:
  /// elevation A_c − h, variance σ_A² + σ_h².
  FilterUpdate update_ground(double t, double camera_altitude, double camera_altitude_sigma,
                             const EstimateWithCovariance& e) noexcept;

  /// Forget everything (target and ground).
  void reset() noexcept;

  bool valid() const noexcept { return valid_; }   ///< target state initialized and not timed out
  double time() const noexcept { return t_; }      ///< time of the target state [s]
  double last_update_time() const noexcept { return t_accept_; }
  const Vec6& state() const noexcept { return x_; }  ///< [p_ned; v_ned]
  const Mat6& covariance() const noexcept { return P_; }
  Vec3 position() const noexcept { return x_.head<3>(); }
  Vec3 velocity() const noexcept { return x_.tail<3>(); }
  Mat3 position_cov() const noexcept { return P_.topLeftCorner<3, 3>(); }
  Mat3 velocity_cov() const noexcept { return P_.bottomRightCorner<3, 3>(); }
  double last_nis() const noexcept { return nis_; }  ///< NIS of the last gated centroid (NaN before)
  int rejections() const noexcept { return rejections_; }

  bool ground_valid() const noexcept { return g_valid_; }
  double ground_time() const noexcept { return g_t_; }
  double ground_elevation() const noexcept { return g_; }  ///< [m, up]; NaN while invalid
  double ground_variance() const noexcept { return g_P_; }
  double ground_last_nis() const noexcept { return g_nis_; }
  int ground_rejections() const noexcept { return g_rejections_; }

 private:
  void initialize(double t, const Vec3& z, const Mat3& R) noexcept;
  void propagate(double dt) noexcept;

  FilterOptions opt_;
  bool valid_ = false;
  double t_ = std::numeric_limits<double>::quiet_NaN();
  double t_accept_ = std::numeric_limits<double>::quiet_NaN();
  Vec6 x_ = Vec6::Constant(std::numeric_limits<double>::quiet_NaN());
  Mat6 P_ = Mat6::Constant(std::numeric_limits<double>::quiet_NaN());
  double nis_ = std::numeric_limits<double>::quiet_NaN();
  int rejections_ = 0;

  bool g_valid_ = false;
  double g_t_ = std::numeric_limits<double>::quiet_NaN();
  double g_t_accept_ = std::numeric_limits<double>::quiet_NaN();
  double g_ = std::numeric_limits<double>::quiet_NaN();
  double g_P_ = std::numeric_limits<double>::quiet_NaN();
  double g_nis_ = std::numeric_limits<double>::quiet_NaN();
  int g_rejections_ = 0;
};

}  // namespace relalt
