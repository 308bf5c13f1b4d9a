// relalt/localization.hpp — the target in NED from two pixels (paper Eq. 2), and friends.
//
// With h from altitude.hpp and the unit-depth rays a, b (camera axes), C_vc = C_cvᵀ:
//   p_P = p_c + h · C_vc · a,   p_Q = p_c + h · C_vc · b,   centroid = (p_P + p_Q)/2.
// Since n·(C_vc a) = 1, both points lie h beyond the camera along the plane normal n
// (for level ground n = e3: h below the camera).
//   Flat-earth localization (Redding/Barber/Beard): the same with h known (an altimeter).
//   Ground elevation under the target: A_c − h, A_c the camera's absolute altitude (up).
//   Velocity from two time-stamped fixes: (p1 − p0)/(t1 − t0).
// Frames: NED local (x north, y east, z down); camera OpenCV axes; see frames.hpp.
// Every call is noexcept. status ok ⇒ every number of the result is finite (h normal and > 0);
// status != ok ⇒ every number is NaN. Finite inputs whose results would overflow (a camera near
// DBL_MAX, l = 1e300 with nearly coincident points) give Status::non_finite_input.
// The bad-input matrix and its tests: docs/robustness.md.
#pragma once

#include "relalt/altitude.hpp"
#include "relalt/camera.hpp"

namespace relalt {

struct EstimateOptions {
  AltitudeOptions altitude{};
  double rotation_tolerance = 1e-6;  ///< max |(C Cᵀ − I)_ij| accepted for C_cv
};

struct Estimate {
  Status status = Status::ok;
  double altitude = std::numeric_limits<double>::quiet_NaN();  ///< h [m]
  Vec2 depths = Vec2::Constant(std::numeric_limits<double>::quiet_NaN());  ///< ranges [m]
  Eigen::Matrix<double, 2, 3, Eigen::RowMajor> points_ned =
      Eigen::Matrix<double, 2, 3, Eigen::RowMajor>::Constant(std::numeric_limits<double>::quiet_NaN());
  Vec3 centroid_ned = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
};

namespace detail {

/// Checks shared by estimate() and localize_flat(); on success d_c is the unit normal in camera axes.
inline Status check_pose(const Intrinsics& K, const Mat3& C_cv, const Vec3& p_c_ned,
                         const Vec3& n_ned, double tol, Vec3* d_c) noexcept {
  if (!(C_cv.allFinite() && p_c_ned.allFinite() && n_ned.allFinite())) return Status::non_finite_input;
  if (!K.valid()) return Status::bad_intrinsics;
  if (!is_rotation(C_cv, tol)) return Status::bad_rotation;
  Vec3 n;
  if (!unit(n_ned, &n)) return Status::bad_plane_normal;
  *d_c = C_cv * n;
  return Status::ok;
}

}  // namespace detail

namespace detail {

/// A failed estimate: the status and NaN everywhere else.
inline Estimate failed(Status s) noexcept {
  Estimate e;
  e.status = s;
  return e;
}

/// Altitude and NED points from bearings and the unit normal d_c (inputs already checked).
inline Estimate locate(const Vec3& s_c, const Vec3& t_c, const Vec3& d_c, const Mat3& C_cv,
                       double length, const Vec3& p_c_ned, const AltitudeOptions& opt) noexcept {
  Estimate e;
  const AltitudeResult a = altitude_from_bearings(s_c, t_c, d_c, length, opt);
  e.status = a.status;
  if (a.status != Status::ok) return e;
  const Mat3 C_vc = C_cv.transpose();
  e.altitude = a.altitude;
  e.depths = a.depths;
  e.points_ned.row(0) = (p_c_ned + a.altitude * (C_vc * a.a_c)).transpose();
  e.points_ned.row(1) = (p_c_ned + a.altitude * (C_vc * a.b_c)).transpose();
  // 0.5·P + 0.5·Q: the same number as (P + Q)/2 but no overflow for points near DBL_MAX.
  e.centroid_ned = (0.5 * e.points_ned.row(0) + 0.5 * e.points_ned.row(1)).transpose();
  // A point or the centroid overflows (a camera position near DBL_MAX): out of range.
  if (!(e.points_ned.allFinite() && e.centroid_ned.allFinite())) return failed(Status::non_finite_input);
  return e;
}

}  // namespace detail

/// Target from two bearings in camera axes (for users with their own camera model).
inline Estimate estimate_from_bearings(const Vec3& s_c, const Vec3& t_c, const Mat3& C_cv,
                                       double length, const Vec3& p_c_ned = Vec3::Zero(),
                                       const Vec3& n_ned = Vec3::UnitZ(),
                                       const EstimateOptions& opt = {}) noexcept {
  if (!(C_cv.allFinite() && p_c_ned.allFinite() && n_ned.allFinite()))
    return detail::failed(Status::non_finite_input);
  if (!is_rotation(C_cv, opt.rotation_tolerance)) return detail::failed(Status::bad_rotation);
  // Only the direction of n matters; scale a huge or tiny one first so C_cv·n cannot overflow.
  const double m = detail::norm_rescale(n_ned);
  const Vec3 n = m > 0.0 ? Vec3(n_ned / m) : n_ned;
  return detail::locate(s_c, t_c, C_cv * n, C_cv, length, p_c_ned, opt.altitude);
}

/// Target from two pixels: the library's main call.
inline Estimate estimate(const Vec2& uv1, const Vec2& uv2, const Intrinsics& K, const Mat3& C_cv,
                         double length, const Vec3& p_c_ned = Vec3::Zero(),
                         const Vec3& n_ned = Vec3::UnitZ(),
                         const EstimateOptions& opt = {}) noexcept {
  if (!(uv1.allFinite() && uv2.allFinite() && std::isfinite(length)))
    return detail::failed(Status::non_finite_input);
  Vec3 d_c, s_c, t_c;
  Status s = detail::check_pose(K, C_cv, p_c_ned, n_ned, opt.rotation_tolerance, &d_c);
  if (s == Status::ok && !(length > 0.0)) s = Status::bad_length;
  if (s == Status::ok) s = unproject(K, uv1, &s_c);
  if (s == Status::ok) s = unproject(K, uv2, &t_c);
  if (s != Status::ok) return detail::failed(s);
  return detail::locate(s_c, t_c, d_c, C_cv, length, p_c_ned, opt.altitude);
}

struct Fix {
  Status status = Status::ok;
  Vec3 p_ned = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
};

/// Flat-earth localization: one pixel, h known (altimeter), plane normal n (default level).
inline Fix localize_flat(const Vec2& uv, const Intrinsics& K, const Mat3& C_cv, double altitude,
                         const Vec3& p_c_ned = Vec3::Zero(), const Vec3& n_ned = Vec3::UnitZ(),
                         const EstimateOptions& opt = {}) noexcept {
  Fix f;
  if (!(uv.allFinite() && std::isfinite(altitude))) {
    f.status = Status::non_finite_input;
    return f;
  }
  Vec3 d_c, s_c;
  Status s = detail::check_pose(K, C_cv, p_c_ned, n_ned, opt.rotation_tolerance, &d_c);
  if (s == Status::ok && !(altitude > 0.0)) s = Status::bad_altitude;
  if (s == Status::ok) s = unproject(K, uv, &s_c);
  const double c = s == Status::ok ? s_c.dot(d_c) : 0.0;
  if (s == Status::ok && !(c > opt.altitude.min_cos && c > 0.0)) s = Status::ray_above_horizon;
  const Vec3 a = s == Status::ok ? Vec3(s_c / c) : Vec3::Zero();
  if (s == Status::ok && !a.allFinite()) s = Status::ray_above_horizon;  // min_cos ~ 0, grazing ray
  if (s != Status::ok) {
    f.status = s;
    return f;
  }
  const Vec3 p = p_c_ned + altitude * (C_cv.transpose() * a);
  if (!p.allFinite()) {  // out of range (an altitude or camera position near DBL_MAX)
    f.status = Status::non_finite_input;
    return f;
  }
  f.p_ned = p;
  return f;
}

/// Ground elevation under the target [m, up]: camera absolute altitude A_c minus h.
inline double ground_elevation(double camera_altitude, double relative_altitude) noexcept {
  return camera_altitude - relative_altitude;
}

struct Velocity {
  Status status = Status::ok;
  Vec3 v_ned = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
};

/// Finite-difference velocity between two fixes [m/s]; Status::bad_time unless t1 > t0.
inline Velocity velocity_from_fixes(const Vec3& p0_ned, double t0, const Vec3& p1_ned,
                                    double t1) noexcept {
  Velocity v;
  if (!(p0_ned.allFinite() && p1_ned.allFinite() && std::isfinite(t0) && std::isfinite(t1))) {
    v.status = Status::non_finite_input;
  } else if (!(t1 > t0)) {
    v.status = Status::bad_time;
  } else {
    const Vec3 vel = (p1_ned - p0_ned) / (t1 - t0);
    if (vel.allFinite()) v.v_ned = vel;
    else v.status = Status::non_finite_input;  // out of range: the difference overflows
  }
  return v;
}

}  // namespace relalt
