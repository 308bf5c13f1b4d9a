#include "relalt/filter.hpp"
#include "relalt/uncertainty.hpp"

#include <cmath>

namespace relalt {

namespace {

bool finite_positive(double v) noexcept { return std::isfinite(v) && v > 0.0; }

}  // namespace

bool FilterOptions::valid() const noexcept {
  return std::isfinite(accel_psd) && accel_psd >= 0.0 && finite_positive(initial_velocity_sigma) &&
         finite_positive(gate) && max_rejections >= 1 && finite_positive(timeout) &&
         std::isfinite(ground_psd) && ground_psd >= 0.0 && finite_positive(ground_gate);
}

void TargetFilter::reset() noexcept { *this = TargetFilter(opt_); }

void TargetFilter::initialize(double t, const Vec3& z, const Mat3& R) noexcept {
  valid_ = true;
  t_ = t_accept_ = t;
  x_.head<3>() = z;
  x_.tail<3>().setZero();
  P_.setZero();
  P_.topLeftCorner<3, 3>() = R;
  P_.bottomRightCorner<3, 3>() =
      Mat3::Identity() * (opt_.initial_velocity_sigma * opt_.initial_velocity_sigma);
  rejections_ = 0;
}

namespace {

/// The Cholesky factor A = L·Lᵀ of a symmetric 3×3 from its lower triangle; false unless A is
/// positive definite (a pivot <= 0 or NaN), as Eigen::LLT decides it. Written out because
/// Eigen's LLT runs its general blocked algorithm even at 3×3 (~10× the instructions).
struct Chol3 {
  double l00, l10, l11, l20, l21, l22;

  bool factor(const Mat3& A) noexcept {
    const double d0 = A(0, 0);
    if (!(d0 > 0.0)) return false;
    l00 = std::sqrt(d0);
    l10 = A(1, 0) / l00;
    l20 = A(2, 0) / l00;
    const double d1 = A(1, 1) - l10 * l10;
    if (!(d1 > 0.0)) return false;
    l11 = std::sqrt(d1);
    l21 = (A(2, 1) - l20 * l10) / l11;
    const double d2 = A(2, 2) - l20 * l20 - l21 * l21;
    if (!(d2 > 0.0)) return false;
    l22 = std::sqrt(d2);
    return true;
  }

  /// A⁻¹·b.
  Vec3 solve(const Vec3& b) const noexcept {
    const double y0 = b(0) / l00;  // L y = b
    const double y1 = (b(1) - l10 * y0) / l11;
    const double y2 = (b(2) - l20 * y0 - l21 * y1) / l22;
    const double x2 = y2 / l22;  // Lᵀ x = y
    const double x1 = (y1 - l21 * x2) / l11;
    const double x0 = (y0 - l10 * x1 - l20 * x2) / l00;
    return Vec3(x0, x1, x2);
  }
};

/// x ← F x;  P ← F P Fᵀ + Q, with F = [[I, dt I], [0, I]] applied blockwise.
void propagate_cv(Vec6& x, Mat6& P, double dt, double q) noexcept {
  x.head<3>() += dt * x.tail<3>();
  const Mat3 Ppp = P.topLeftCorner<3, 3>(), Ppv = P.topRightCorner<3, 3>(),
             Pvv = P.bottomRightCorner<3, 3>();
  const double dt2 = dt * dt;
  const Mat3 I = Mat3::Identity();
  P.topLeftCorner<3, 3>() = Ppp + dt * (Ppv + Ppv.transpose()) + dt2 * Pvv + (q * dt2 * dt / 3.0) * I;
  P.topRightCorner<3, 3>() = Ppv + dt * Pvv + (q * dt2 / 2.0) * I;
  P.bottomLeftCorner<3, 3>() = P.topRightCorner<3, 3>().transpose();
  P.bottomRightCorner<3, 3>() = Pvv + (q * dt) * I;
}

}  // namespace

void TargetFilter::propagate(double dt) noexcept {
  if (dt != 0.0) propagate_cv(x_, P_, dt, opt_.accel_psd);
}

Status TargetFilter::predict(double t) noexcept {
  if (!std::isfinite(t)) return Status::non_finite_input;
  if (!valid_) return Status::not_initialized;
  if (t < t_) return Status::bad_time;
  if (t - t_accept_ > opt_.timeout) {
    valid_ = false;
    return Status::not_initialized;
  }
  propagate(t - t_);
  t_ = t;
  return Status::ok;
}

FilterUpdate TargetFilter::update(double t, const Vec3& z, const Mat3& R) noexcept {
  FilterUpdate u;
  u.rejections = rejections_;
  if (!(std::isfinite(t) && z.allFinite() && R.allFinite())) {
    u.status = Status::non_finite_input;
    return u;
  }
  // A measurement covariance must be symmetric and positive definite (it becomes P at a reset).
  Chol3 LR;
  if (!detail::is_symmetric(R) || !LR.factor(R)) {
    u.status = Status::bad_covariance;
    return u;
  }
  if (valid_ && t < t_) {
    u.status = Status::bad_time;
    return u;
  }
  if (!valid_ || t - t_accept_ > opt_.timeout) {
    initialize(t, z, R);
    u.status = Status::ok;
    u.accepted = u.initialized = true;
    u.rejections = 0;
    return u;
  }
  // Innovation against the prediction at t (computed without committing, so that a measurement
  // whose S fails to factor leaves the filter exactly as it was).
  Vec6 x = x_;
  Mat6 P = P_;
  if (t != t_) propagate_cv(x, P, t - t_, opt_.accel_psd);
  const Vec3 y = z - x.head<3>();
  const Mat3 S = P.topLeftCorner<3, 3>() + R;
  Chol3 LS;
  if (!LS.factor(S)) {
    u.status = Status::bad_covariance;
    return u;
  }
  const double nis = y.dot(LS.solve(y));
  x_ = x;
  P_ = P;
  t_ = t;
  nis_ = u.nis = nis;
  if (!(nis <= opt_.gate)) {
    ++rejections_;
    if (rejections_ >= opt_.max_rejections) {
      initialize(t, z, R);
      u.status = Status::ok;
      u.accepted = u.initialized = true;
      u.rejections = 0;
      return u;
    }
    u.status = Status::rejected_outlier;
    u.rejections = rejections_;
    return u;
  }
  // K = P Hᵀ S⁻¹ (6×3) with H = [I 0]; Joseph form P ← (I − KH) P (I − KH)ᵀ + K R Kᵀ, where
  // (I − KH)·X = X − K·X.topRows(3) and X·(I − KH)ᵀ = X − X.leftCols(3)·Kᵀ: no 6×6 product.
  Eigen::Matrix<double, 6, 3> K;  // Kᵀ = S⁻¹·H·P, column by column (P symmetric)
  for (int i = 0; i < 6; ++i) K.row(i) = LS.solve(P_.col(i).head<3>()).transpose();
  x_ += K * y;
  Mat6 A = P_;
  A.noalias() -= K * P_.topRows<3>();
  Mat6 B = A;
  B.noalias() -= A.leftCols<3>() * K.transpose();
  const Eigen::Matrix<double, 6, 3> KR = K * R;
  B.noalias() += KR * K.transpose();
  P_ = 0.5 * (B + B.transpose());
  t_accept_ = t;
  rejections_ = 0;
  u.status = Status::ok;
  u.accepted = true;
  u.rejections = 0;
  return u;
}

FilterUpdate TargetFilter::update(double t, const EstimateWithCovariance& e) noexcept {
  if (e.status != Status::ok) {
    FilterUpdate u;
    u.status = e.status;
    u.rejections = rejections_;
    return u;
  }
  return update(t, e.centroid_ned, e.centroid_cov);
}

FilterUpdate TargetFilter::update_ground(double t, double z, double var) noexcept {
  FilterUpdate u;
  u.rejections = g_rejections_;
  if (!(std::isfinite(t) && std::isfinite(z) && std::isfinite(var))) {
    u.status = Status::non_finite_input;
    return u;
  }
  if (!(var > 0.0)) {
    u.status = Status::bad_covariance;
    return u;
  }
  if (g_valid_ && t < g_t_) {
    u.status = Status::bad_time;
    return u;
  }
  auto init = [&] {
    g_valid_ = true;
    g_t_ = g_t_accept_ = t;
    g_ = z;
    g_P_ = var;
    g_rejections_ = 0;
    u.status = Status::ok;
    u.accepted = u.initialized = true;
    u.rejections = 0;
  };
  if (!g_valid_ || t - g_t_accept_ > opt_.timeout) {
    init();
    return u;
  }
  g_P_ += opt_.ground_psd * (t - g_t_);
  g_t_ = t;
  const double y = z - g_, S = g_P_ + var;
  g_nis_ = u.nis = y * y / S;
  if (!(u.nis <= opt_.ground_gate)) {
    if (++g_rejections_ >= opt_.max_rejections) {
      const double nis = u.nis;
      init();
      u.nis = nis;
      return u;
    }
    u.status = Status::rejected_outlier;
    u.rejections = g_rejections_;
    return u;
  }
  const double K = g_P_ / S;
  g_ += K * y;
  g_P_ = (1.0 - K) * (1.0 - K) * g_P_ + K * K * var;  // Joseph form
  g_t_accept_ = t;
  g_rejections_ = 0;
  u.status = Status::ok;
  u.accepted = true;
  u.rejections = 0;
  return u;
}

FilterUpdate TargetFilter::update_ground(double t, double camera_altitude,
                                         double camera_altitude_sigma,
                                         const EstimateWithCovariance& e) noexcept {
  if (e.status != Status::ok) {
    FilterUpdate u;
    u.status = e.status;
    u.rejections = g_rejections_;
    return u;
  }
  if (!(std::isfinite(camera_altitude_sigma) && camera_altitude_sigma >= 0.0)) {
    FilterUpdate u;
    u.status = std::isfinite(camera_altitude_sigma) ? Status::bad_covariance : Status::non_finite_input;
    u.rejections = g_rejections_;
    return u;
  }
  return update_ground(t, relalt::ground_elevation(camera_altitude, e.altitude),
                       camera_altitude_sigma * camera_altitude_sigma + e.altitude_sigma * e.altitude_sigma);
}

}  // namespace relalt
