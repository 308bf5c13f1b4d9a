#include "relalt/filter.hpp"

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

void TargetFilter::propagate(double dt) noexcept {
  if (dt == 0.0) return;
  // x ← F x;  P ← F P Fᵀ + Q, with F = [[I, dt I], [0, I]] applied blockwise.
  x_.head<3>() += dt * x_.tail<3>();
  const Mat3 Ppp = P_.topLeftCorner<3, 3>(), Ppv = P_.topRightCorner<3, 3>(),
             Pvv = P_.bottomRightCorner<3, 3>();
  const double q = opt_.accel_psd, dt2 = dt * dt;
  const Mat3 I = Mat3::Identity();
  P_.topLeftCorner<3, 3>() = Ppp + dt * (Ppv + Ppv.transpose()) + dt2 * Pvv + (q * dt2 * dt / 3.0) * I;
  P_.topRightCorner<3, 3>() = Ppv + dt * Pvv + (q * dt2 / 2.0) * I;
  P_.bottomLeftCorner<3, 3>() = P_.topRightCorner<3, 3>().transpose();
  P_.bottomRightCorner<3, 3>() = Pvv + (q * dt) * I;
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
  const Eigen::LLT<Mat3> LR(R);
  if (!is_covariance(R) || LR.info() != Eigen::Success) {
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
  TargetFilter pred = *this;
  pred.propagate(t - t_);
  pred.t_ = t;
  const Vec3 y = z - pred.x_.head<3>();
  const Mat3 S = pred.P_.topLeftCorner<3, 3>() + R;
  const Eigen::LLT<Mat3> LS(S);
  if (LS.info() != Eigen::Success) {
    u.status = Status::bad_covariance;
    return u;
  }
  const double nis = y.dot(LS.solve(y));
  *this = pred;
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
  // K = P Hᵀ S⁻¹ (6×3); Joseph form P ← (I − KH) P (I − KH)ᵀ + K R Kᵀ.
  const Eigen::Matrix<double, 6, 3> PHt = P_.leftCols<3>();
  const Eigen::Matrix<double, 6, 3> K = LS.solve(PHt.transpose()).transpose();
  x_ += K * y;
  Mat6 IKH = Mat6::Identity();
  IKH.leftCols<3>() -= K;
  P_ = IKH * P_ * IKH.transpose() + K * R * K.transpose();
  P_ = 0.5 * (P_ + P_.transpose()).eval();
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
