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

#include <algorithm>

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

namespace detail {

/// estimate() by the reference path: the checks and the math exactly as docs/design.md ("The math") states them,
/// one status per degenerate case. estimate() takes the fast path below first and comes here
/// only for a frame it cannot vouch for (a failing or near-threshold frame).
inline Estimate estimate_reference(const Vec2& uv1, const Vec2& uv2, const Intrinsics& K,
                                   const Mat3& C_cv, double length, const Vec3& p_c_ned,
                                   const Vec3& n_ned, const EstimateOptions& opt) noexcept {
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

/// Margins of the fast path (see kernel_scale): far above the rounding differences between it
/// and the reference path (~1e-15), far below any threshold a user would set.
constexpr double kFastCosMargin = 1e-13;   ///< absolute, on cos α and cos β
constexpr double kFastSepMargin = 1e-13;   ///< relative to ‖a‖ + ‖b‖, on ‖a − b‖
constexpr double kFastMaxCoord = 1e50;     ///< |x|, |y| of the normalized coordinates
constexpr double kFastMaxValue = 1e100;
/// Lengths below this take the reference path (it tells an underflowing h from a tiny one).
constexpr double kFastMinLength = 1e-100;    ///< smaller lengths take the reference path
constexpr double kFastMaxDepth = 1e200;    ///< ranges λ1, λ2

/// The fast paths' rotation check: C_cv (row-major c00…c22) orthonormal within tol less a
/// margin, det > 0.5, all finite. Cheaper than is_rotation() and branch-free; it implies
/// is_rotation(C_cv, tol) for tol <= kMaxFastTolerance, where the rounding of C Cᵀ − I and of
/// det differs between the two by < 1e-14, far under the 1e-13 margin. A matrix it rejects
/// goes to the reference path, which decides with is_rotation() itself.
constexpr double kMaxFastTolerance = 1.0;
constexpr double kRotationMargin = 1e-13;

inline bool rotation_ok(double c00, double c01, double c02, double c10, double c11, double c12,
                        double c20, double c21, double c22, double tol) noexcept {
  const double e00 = c00 * c00 + c01 * c01 + c02 * c02 - 1.0;
  const double e11 = c10 * c10 + c11 * c11 + c12 * c12 - 1.0;
  const double e22 = c20 * c20 + c21 * c21 + c22 * c22 - 1.0;
  const double e01 = c00 * c10 + c01 * c11 + c02 * c12;
  const double e02 = c00 * c20 + c01 * c21 + c02 * c22;
  const double e12 = c10 * c20 + c11 * c21 + c12 * c22;
  const double det = c00 * (c11 * c22 - c12 * c21) - c01 * (c10 * c22 - c12 * c20) +
                     c02 * (c10 * c21 - c11 * c20);
  const double t = tol - kRotationMargin;
  // int & bool: branch-free, and no -Wbitwise-instead-of-logical (Clang).
  return static_cast<int>(std::abs(e00) <= t) & (std::abs(e11) <= t) & (std::abs(e22) <= t) &
         (std::abs(e01) <= t) & (std::abs(e02) <= t) & (std::abs(e12) <= t) & (det > 0.5);
}

/// The hot path of estimate() for one frame in plain doubles and without branches, so that
/// estimate_batch() runs it in SIMD lanes over many frames while estimate() runs the very same
/// code for one: both give bit-identical numbers.
///
/// In: normalized undistorted coordinates (x1, y1), (x2, y2) of the two points, i.e. bearings
/// s = (x1, y1, 1), t = (x2, y2, 1); C_cv row-major c00…c22; the unit plane normal (n0, n1, n2)
/// in NED; the length l; the camera centre p. The math of docs/design.md, rearranged so that only two
/// divisions and one square root lie on the dependency chain to the points. With g = C_cv n
/// (unit to the rotation tolerance), ĝ = g/‖g‖, a = s/(s·ĝ), b = t/(t·ĝ):
///   a − b = ‖g‖ w / ((s·g)(t·g)),   w = (t·g) s − (s·g) t,
/// so with k = l/‖w‖:
///   h = l/‖a − b‖ = k (s·g)(t·g)/‖g‖,   h a = k (t·g) s,   h b = k (s·g) t,
///   P = p + k (t·g) C_vc s,   Q = p + k (s·g) C_vc t,   M = (P + Q)/2,
///   λ1 = h‖a‖ = k (t·g)‖s‖,   λ2 = k (s·g)‖t‖,
///   cos α = (s·g)/(‖s‖‖g‖),   cos β = (t·g)/(‖t‖‖g‖).
/// Returns true only when the reference path would certainly return Status::ok for this frame:
/// l in (0, 1e100], |p| <= 1e100, ‖s‖, ‖t‖ <= 1e50, cos α, cos β above min_cos by a margin,
/// ‖a − b‖ above min_separation by a margin, ranges below 1e200. (The caller checks the pose: rotation,
/// intrinsics, normal.) The outputs are meaningful only when it returns true.
/// It is two stages, which estimate_batch() runs as two loops (fewer live values per loop, so
/// fewer register spills with SSE2's 16 registers): kernel_scale() (h, ranges, the scale factors
/// k (t·g), k (s·g), every check but p's) and kernel_points() (P, Q, M, p's check).
struct KernelScale {
  double h, dep1, dep2, ks, kt;
};
struct KernelOut {
  double h, dep1, dep2, P0, P1, P2, Q0, Q1, Q2, M0, M1, M2;
};

inline bool kernel_scale(double x1, double y1, double x2, double y2, double c00, double c01,
                         double c02, double c10, double c11, double c12, double c20, double c21,
                         double c22, double n0, double n1, double n2, double l, double min_cos,
                         double min_sep, KernelScale& o) noexcept {
  const double g0 = c00 * n0 + c01 * n1 + c02 * n2;  // g = C_cv n
  const double g1 = c10 * n0 + c11 * n1 + c12 * n2;
  const double g2 = c20 * n0 + c21 * n1 + c22 * n2;
  const double gn = std::sqrt(g0 * g0 + g1 * g1 + g2 * g2);
  const double sg = x1 * g0 + y1 * g1 + g2;  // s·g
  const double tg = x2 * g0 + y2 * g1 + g2;  // t·g
  const double sn = std::sqrt(x1 * x1 + y1 * y1 + 1.0);  // ‖s‖
  const double tn = std::sqrt(x2 * x2 + y2 * y2 + 1.0);  // ‖t‖
  const double w0 = x1 * tg - x2 * sg, w1 = y1 * tg - y2 * sg, w2 = tg - sg;
  const double wn = std::sqrt(w0 * w0 + w1 * w1 + w2 * w2);
  const double ign = 1.0 / gn;
  const double k = l / wn;
  const double stg = sg * tg;
  o.ks = k * tg;  // h a = ks s
  o.kt = k * sg;  // h b = kt t
  o.h = (k * stg) * ign;
  o.dep1 = o.ks * sn;
  o.dep2 = o.kt * tn;
  // cos α > min_cos ⇔ s·g > min_cos ‖s‖‖g‖; given both, ‖a − b‖ > m ⇔ ‖w‖ > m (s·g)(t·g)/‖g‖,
  // and (‖a‖ + ‖b‖)(s·g)(t·g)/‖g‖ = ‖s‖(t·g) + ‖t‖(s·g). ‖s‖ <= 1e50 bounds |x1|, |y1| (and fails for
  // a NaN or Inf in them); likewise ‖t‖.
  // Non-short-circuit &: no branches, and a NaN anywhere fails its comparison.
  // A ray at or above the horizon never passes, whatever min_cos says (NaN fails too).
  // std::max(min_cos, 0): 0 for a negative min_cos, NaN stays NaN; one select, so the loop of
  // estimate_batch() still vectorizes (a nested ?: here made it scalar).
  const double cos_min = std::max(min_cos, 0.0) + kFastCosMargin;
  return (sn <= kFastMaxCoord) & (tn <= kFastMaxCoord) & (l >= kFastMinLength) & (l <= kFastMaxValue) &
         (sg > cos_min * (sn * gn)) & (tg > cos_min * (tn * gn)) &
         (wn > min_sep * stg * ign + kFastSepMargin * (sn * tg + tn * sg)) &
         (o.dep1 <= kFastMaxDepth) & (o.dep2 <= kFastMaxDepth);
}

inline bool kernel_points(double x1, double y1, double x2, double y2, double c00, double c01,
                          double c02, double c10, double c11, double c12, double c20, double c21,
                          double c22, double ks, double kt, double p0, double p1, double p2,
                          KernelOut& o) noexcept {
  o.P0 = p0 + ks * (c00 * x1 + c10 * y1 + c20);  // C_vc s = C_cvᵀ s
  o.P1 = p1 + ks * (c01 * x1 + c11 * y1 + c21);
  o.P2 = p2 + ks * (c02 * x1 + c12 * y1 + c22);
  o.Q0 = p0 + kt * (c00 * x2 + c10 * y2 + c20);
  o.Q1 = p1 + kt * (c01 * x2 + c11 * y2 + c21);
  o.Q2 = p2 + kt * (c02 * x2 + c12 * y2 + c22);
  o.M0 = 0.5 * (o.P0 + o.Q0);
  o.M1 = 0.5 * (o.P1 + o.Q1);
  o.M2 = 0.5 * (o.P2 + o.Q2);
  return static_cast<int>(std::abs(p0) <= kFastMaxValue) & (std::abs(p1) <= kFastMaxValue) &
         (std::abs(p2) <= kFastMaxValue);
}

inline bool locate_kernel(double x1, double y1, double x2, double y2,
                          double c00, double c01, double c02, double c10, double c11, double c12,
                          double c20, double c21, double c22, double n0, double n1, double n2,
                          double l, double p0, double p1, double p2, double min_cos,
                          double min_sep, KernelOut& o) noexcept {
  KernelScale k;
  const bool ok1 = kernel_scale(x1, y1, x2, y2, c00, c01, c02, c10, c11, c12, c20, c21, c22, n0,
                                n1, n2, l, min_cos, min_sep, k);
  const bool ok2 = kernel_points(x1, y1, x2, y2, c00, c01, c02, c10, c11, c12, c20, c21, c22,
                                 k.ks, k.kt, p0, p1, p2, o);
  o.h = k.h;
  o.dep1 = k.dep1;
  o.dep2 = k.dep2;
  return ok1 & ok2;
}

inline void store(const KernelOut& k, Estimate& e) noexcept {
  e.status = Status::ok;
  e.altitude = k.h;
  e.depths = Vec2(k.dep1, k.dep2);
  e.points_ned << k.P0, k.P1, k.P2, k.Q0, k.Q1, k.Q2;
  e.centroid_ned = Vec3(k.M0, k.M1, k.M2);
}

/// Normalized coordinates of a pixel without distortion: ((u − cx)/fx, (v − cy)/fy), the
/// divisions done as products with 1/fx, 1/fy (estimate_batch computes those once).
inline Vec2 normalized_pinhole(const Vec2& uv, const Intrinsics& K, double ifx, double ify) noexcept {
  return Vec2((uv.x() - K.cx) * ifx, (uv.y() - K.cy) * ify);
}

}  // namespace detail

/// Target from two pixels: the library's main call.
///
/// Every frame takes the fast path (detail::locate_kernel) when it can vouch for the result;
/// a frame that fails or lies near a threshold is redone by detail::estimate_reference, so the
/// statuses are the reference path's and the numbers agree with it to rounding (~1e-15).
inline Estimate estimate(const Vec2& uv1, const Vec2& uv2, const Intrinsics& K, const Mat3& C_cv,
                         double length, const Vec3& p_c_ned = Vec3::Zero(),
                         const Vec3& n_ned = Vec3::UnitZ(),
                         const EstimateOptions& opt = {}) noexcept {
  const double tol = opt.rotation_tolerance;
  if (uv1.allFinite() && uv2.allFinite() && n_ned.allFinite() && K.valid() &&
      (tol <= detail::kMaxFastTolerance
           ? detail::rotation_ok(C_cv(0, 0), C_cv(0, 1), C_cv(0, 2), C_cv(1, 0), C_cv(1, 1),
                                 C_cv(1, 2), C_cv(2, 0), C_cv(2, 1), C_cv(2, 2), tol)
           : is_rotation(C_cv, tol))) {
    const double nn = n_ned.norm();
    if (nn > 0.0) {
      const Vec3 n = n_ned / nn;
      Vec2 xy1, xy2;
      bool ok = true;
      if (!K.has_distortion()) {
        const double ifx = 1.0 / K.fx, ify = 1.0 / K.fy;
        xy1 = detail::normalized_pinhole(uv1, K, ifx, ify);
        xy2 = detail::normalized_pinhole(uv2, K, ifx, ify);
      } else {
        ok = undistort(K, uv1, &xy1) == Status::ok && undistort(K, uv2, &xy2) == Status::ok;
      }
      detail::KernelOut k;
      if (ok && detail::locate_kernel(xy1.x(), xy1.y(), xy2.x(), xy2.y(), C_cv(0, 0), C_cv(0, 1),
                                      C_cv(0, 2), C_cv(1, 0), C_cv(1, 1), C_cv(1, 2), C_cv(2, 0),
                                      C_cv(2, 1), C_cv(2, 2), n.x(), n.y(), n.z(), length,
                                      p_c_ned.x(), p_c_ned.y(), p_c_ned.z(), opt.altitude.min_cos,
                                      opt.altitude.min_separation, k)) {
        Estimate e;
        detail::store(k, e);
        return e;
      }
    }
  }
  return detail::estimate_reference(uv1, uv2, K, C_cv, length, p_c_ned, n_ned, opt);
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
  Vec3 d_c = Vec3::Zero(), s_c = Vec3::Zero();  // set by check_pose/unproject when ok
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
