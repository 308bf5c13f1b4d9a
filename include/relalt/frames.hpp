// relalt/frames.hpp — rotation builders and the camera position (paper Eqs. 11–13, §II HTMs).
//
// Frames (docs/design.md, Conventions):
//   v  vehicle/local NED: x north, y east, z down.           altitude (up) = −z
//   b  body FRD: x forward, y right, z down.
//   g  gimbal: x along the optical axis. Azimuth about body z, then elevation;
//      POSITIVE elevation tilts the axis DOWN (+90° = nadir with a level body).
//      Beard & McLain's book code uses the opposite sign (−90° = nadir).
//   c  camera, OpenCV axes: x right (u), y down (v), z along the optical axis.
//
// C_ab maps components in frame b to components in frame a:  x_a = C_ab · x_b.
//   C_bv  (Eq. 13)  3-2-1 Euler: yaw ψ about z, pitch θ about y, roll φ about x.
//   C_gb  (Eq. 12)  gimbal azimuth/elevation.
//   C_cg            mount: Mount::opencv = [[0,1,0],[0,0,1],[1,0,0]] (default),
//                          Mount::paper  = [[0,0,−1],[0,1,0],[1,0,0]] (Eq. 11).
//   C_cv = C_cg · C_gb · C_bv   (Eq. 10)
//
// Quaternions are Hamilton, scalar first, rotating body vectors into NED (q_vb, as PX4's
// vehicle_attitude.q): x_v = q ⊗ x_b ⊗ q*,  so C_bv = R(q_vb)ᵀ.
//
// These builders are pure math: they assume finite input (a NaN angle yields a NaN matrix,
// which estimate() then rejects with Status::non_finite_input).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>
#include <cstdint>

namespace relalt {

using Mat3 = Eigen::Matrix3d;
using Vec3 = Eigen::Vector3d;
using Vec2 = Eigen::Vector2d;

enum class Mount : std::uint8_t {
  opencv = 0,  ///< camera x = gimbal y, camera y = gimbal z, camera z = gimbal x (optical axis)
  paper = 1,   ///< the paper's Eq. 11
};

/// C_bv, paper Eq. 13: NED components → body components, 3-2-1 Euler angles [rad].
inline Mat3 body_from_ned(double roll, double pitch, double yaw) noexcept {
  const double cf = std::cos(roll), sf = std::sin(roll);
  const double ct = std::cos(pitch), st = std::sin(pitch);
  const double cp = std::cos(yaw), sp = std::sin(yaw);
  Mat3 C;
  C << ct * cp, ct * sp, -st,
       sf * st * cp - cf * sp, sf * st * sp + cf * cp, sf * ct,
       cf * st * cp + sf * sp, cf * st * sp - sf * cp, cf * ct;
  return C;
}

namespace detail {

/// Largest |v_i| when Σ v_i² would overflow, underflow or lose precision (subnormal), else 0:
/// callers divide by it first. Plain normalization stays bit-for-bit the usual `v / ‖v‖`.
template <typename V>
inline double norm_rescale(const V& v) noexcept {
  const double sq = v.squaredNorm();
  if (sq > 1e-290 && sq < 1e290) return 0.0;
  return v.cwiseAbs().maxCoeff();
}

/// u = v / ‖v‖ without overflow or underflow in ‖v‖ (v finite). False, u untouched, for v = 0.
template <typename V>
inline bool unit(const V& v, V* u) noexcept {
  const double m = norm_rescale(v);
  if (m == 0.0) {
    const double n = std::sqrt(v.squaredNorm());
    if (!(n > 0.0)) return false;
    *u = v / n;
    return true;
  }
  if (!(m > 0.0 && std::isfinite(m))) return false;
  const V w = v / m;
  *u = w / std::sqrt(w.squaredNorm());
  return true;
}

}  // namespace detail

/// C_bv from the Hamilton quaternion q_vb = (w, x, y, z) (body → NED). Normalized here (any
/// finite non-zero magnitude; a zero quaternion gives NaN).
inline Mat3 body_from_ned_quaternion(double w, double x, double y, double z) noexcept {
  const double m = detail::norm_rescale(Eigen::Vector4d(w, x, y, z));
  if (m > 0.0 && std::isfinite(m)) {
    w /= m; x /= m; y /= m; z /= m;
  }
  const double n = std::sqrt(w * w + x * x + y * y + z * z);
  w /= n; x /= n; y /= n; z /= n;
  // R(q) (body → NED), transposed in place.
  Mat3 C;
  C << 1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y),
       2 * (x * y - w * z), 1 - 2 * (x * x + z * z), 2 * (y * z + w * x),
       2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y);
  return C;
}

/// C_gb, paper Eq. 12: body components → gimbal components [rad].
inline Mat3 gimbal_from_body(double azimuth, double elevation) noexcept {
  const double ca = std::cos(azimuth), sa = std::sin(azimuth);
  const double ce = std::cos(elevation), se = std::sin(elevation);
  Mat3 C;
  C << ce * ca, ce * sa, se,
       -sa, ca, 0.0,
       -se * ca, -se * sa, ce;
  return C;
}

/// C_cg: gimbal components → camera components for a named mount.
inline Mat3 camera_from_gimbal(Mount mount = Mount::opencv) noexcept {
  Mat3 C;
  if (mount == Mount::paper) {
    C << 0, 0, -1,
         0, 1, 0,
         1, 0, 0;
  } else {
    C << 0, 1, 0,
         0, 0, 1,
         1, 0, 0;
  }
  return C;
}

/// C_cv = C_cg · C_gb · C_bv (Eq. 10) from Euler angles and gimbal angles [rad].
inline Mat3 camera_from_ned(double roll, double pitch, double yaw, double azimuth,
                            double elevation, Mount mount = Mount::opencv) noexcept {
  return camera_from_gimbal(mount) * gimbal_from_body(azimuth, elevation) *
         body_from_ned(roll, pitch, yaw);
}

/// Camera centre in NED with lever arms (the paper's HTMs, §II):
///   p_c = p_uav + C_vb · r_b + C_vg · r_g
/// r_b: gimbal pivot from the UAV reference point, body axes;
/// r_g: camera centre from the pivot, gimbal axes (C_vg = (C_gb · C_bv)ᵀ).
inline Vec3 camera_position(const Vec3& p_uav_ned, const Mat3& C_bv, const Vec3& r_b,
                            const Mat3& C_gb, const Vec3& r_g) noexcept {
  return p_uav_ned + C_bv.transpose() * r_b + (C_gb * C_bv).transpose() * r_g;
}

/// Fixed mount (no gimbal offset): p_c = p_uav + C_vb · r_b.
inline Vec3 camera_position(const Vec3& p_uav_ned, const Mat3& C_bv, const Vec3& r_b) noexcept {
  return p_uav_ned + C_bv.transpose() * r_b;
}

/// True when R is finite, ‖R Rᵀ − I‖_max <= tol and det R > 0.
inline bool is_rotation(const Mat3& R, double tol = 1e-6) noexcept {
  if (!R.allFinite()) return false;
  const Mat3 E = R * R.transpose() - Mat3::Identity();
  return E.cwiseAbs().maxCoeff() <= tol && R.determinant() > 0.0;
}

}  // namespace relalt
