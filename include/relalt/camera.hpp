// relalt/camera.hpp — pinhole intrinsics with OpenCV distortion; pixel ↔ unit bearing.
//
// Camera frame c (OpenCV): x right (u), y down (v), z along the optical axis.
// Pixels (u, v): origin at the centre of the top-left pixel, as OpenCV.
// Model (OpenCV's, k1 k2 p1 p2 k3), for a point X_c with z > 0:
//   x = X/Z, y = Y/Z, r² = x² + y²,  ρ = 1 + k1 r² + k2 r⁴ + k3 r⁶
//   x_d = x ρ + 2 p1 x y + p2 (r² + 2x²),   y_d = y ρ + p1 (r² + 2y²) + 2 p2 x y
//   u = fx x_d + cx,  v = fy y_d + cy
// The paper's s = [s_x, s_y, f] is the case fx = fy = f, (cx, cy) the centre, no distortion.
//
// Undistortion inverts the model by damped Newton iteration (analytic Jacobian), to ~1e-15 in
// normalized coordinates, unlike cv::undistortPoints' fixed 5-step iteration. A pixel whose
// inverse is not unique (beyond the fold of a strongly distorting model) is rejected.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>

#include "relalt/frames.hpp"
#include "relalt/status.hpp"

namespace relalt {

struct Intrinsics {
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;
  std::array<double, 5> distortion{};  ///< OpenCV order: k1, k2, p1, p2, k3

  bool has_distortion() const noexcept {
    for (double k : distortion)
      if (k != 0.0) return true;
    return false;
  }
  /// Finite everything, fx > 0, fy > 0.
  bool valid() const noexcept {
    if (!(std::isfinite(fx) && std::isfinite(fy) && std::isfinite(cx) && std::isfinite(cy)))
      return false;
    for (double k : distortion)
      if (!std::isfinite(k)) return false;
    return fx > 0.0 && fy > 0.0;
  }
};

namespace detail {

/// Distortion of normalized coordinates xy, and its Jacobian J_xd_x.
inline Vec2 distort(const std::array<double, 5>& k, const Vec2& xy,
                    Eigen::Matrix2d* J_xd_x = nullptr) noexcept {
  const double k1 = k[0], k2 = k[1], p1 = k[2], p2 = k[3], k3 = k[4];
  const double x = xy.x(), y = xy.y();
  const double r2 = x * x + y * y;
  const double rho = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
  Vec2 d(x * rho + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
         y * rho + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y);
  if (J_xd_x) {
    const double drho = 2.0 * k1 + r2 * (4.0 * k2 + 6.0 * k3 * r2);  // ∂ρ/∂(r²)·2
    const double off = drho * x * y + 2.0 * p1 * x + 2.0 * p2 * y;
    // Element by element, not Eigen's comma initializer: inlined through the Python module's
    // LTO build (GCC 12), the comma form left three of the four entries unwritten.
    Eigen::Matrix2d& J = *J_xd_x;
    J(0, 0) = rho + drho * x * x + 2.0 * p1 * y + 6.0 * p2 * x;
    J(0, 1) = off;
    J(1, 0) = off;
    J(1, 1) = rho + drho * y * y + 6.0 * p1 * y + 2.0 * p2 * x;
  }
  return d;
}

/// True when the radial map r ↦ r·ρ(r) is increasing on [0, √r2]: the inverse found there is
/// the physical one (beyond the fold a second, meaningless root exists).
/// d(rρ)/dr = g(s) = 1 + 3k1 s + 5k2 s² + 7k3 s³ with s = r²; min of g over [0, r2] is at an end
/// or where g'(s) = 3k1 + 10k2 s + 21k3 s² = 0.
inline bool radial_monotone(const std::array<double, 5>& k, double r2) noexcept {
  const double k1 = k[0], k2 = k[1], k3 = k[4];
  auto g = [&](double s) { return 1.0 + s * (3.0 * k1 + s * (5.0 * k2 + s * 7.0 * k3)); };
  if (!(g(r2) > 0.0)) return false;
  const double A = 21.0 * k3, B = 10.0 * k2, C = 3.0 * k1;
  double roots[2];
  int n = 0;
  if (A == 0.0) {
    if (B != 0.0) roots[n++] = -C / B;
  } else {
    // The stable form (no cancellation when |4AC| << B², e.g. a tiny k3: the textbook formula
    // then loses the critical point and calls a folded model monotone).
    const double disc = B * B - 4.0 * A * C;
    if (!std::isfinite(disc)) return false;  // |k| ~ 1e150: no meaningful lens
    if (disc >= 0.0) {
      const double q = -0.5 * (B + std::copysign(std::sqrt(disc), B));
      roots[n++] = q / A;
      if (q != 0.0) roots[n++] = C / q;
    }
  }
  for (int i = 0; i < n; ++i)
    if (roots[i] > 0.0 && roots[i] < r2 && !(g(roots[i]) > 0.0)) return false;
  return true;
}

}  // namespace detail

/// Camera-frame point (any scale, z > 0) → pixel. Status::behind_camera when z <= 0,
/// bad_intrinsics unless K.valid(), non_finite_input for a non-finite point or a pixel that
/// overflows (*uv is then not finite).
inline Status project(const Intrinsics& K, const Vec3& X_c, Vec2* uv) noexcept {
  if (!X_c.allFinite()) return Status::non_finite_input;
  if (!K.valid()) return Status::bad_intrinsics;
  if (!(X_c.z() > 0.0)) return Status::behind_camera;
  Vec2 xy(X_c.x() / X_c.z(), X_c.y() / X_c.z());
  if (K.has_distortion()) xy = detail::distort(K.distortion, xy);
  *uv = Vec2(K.fx * xy.x() + K.cx, K.fy * xy.y() + K.cy);
  return uv->allFinite() ? Status::ok : Status::non_finite_input;
}

/// Pixel → normalized undistorted coordinates (x, y) with X_c ∝ (x, y, 1). *xy is written only
/// on success. bad_intrinsics unless K.valid(); non_finite_input for a non-finite pixel or one so
/// far out that (u − cx)/fx overflows.
inline Status undistort(const Intrinsics& K, const Vec2& uv, Vec2* xy) noexcept {
  if (!uv.allFinite()) return Status::non_finite_input;
  if (!K.valid()) return Status::bad_intrinsics;
  const Vec2 xd((uv.x() - K.cx) / K.fx, (uv.y() - K.cy) / K.fy);
  if (!xd.allFinite()) return Status::non_finite_input;
  if (!K.has_distortion()) {
    *xy = xd;
    return Status::ok;
  }
  // Damped Newton on distort(x) = xd, started at xd. Bounded: never more than 60 steps.
  Vec2 x = xd;
  Eigen::Matrix2d J;
  Vec2 r = detail::distort(K.distortion, x, &J) - xd;
  double rn = r.squaredNorm();
  const double tol2 = 1e-30 * (1.0 + xd.squaredNorm());
  for (int it = 0; it < 40 && rn > tol2; ++it) {
    const double det = J.determinant();
    if (!(std::abs(det) > 1e-300)) return Status::undistort_failed;
    const Vec2 step((J(1, 1) * r.x() - J(0, 1) * r.y()) / det,
                    (J(0, 0) * r.y() - J(1, 0) * r.x()) / det);
    double a = 1.0;
    for (int ls = 0; ls < 20; ++ls, a *= 0.5) {
      const Vec2 xn = x - a * step;
      Eigen::Matrix2d Jn;
      const Vec2 rnv = detail::distort(K.distortion, xn, &Jn) - xd;
      if (rnv.squaredNorm() < rn) {
        x = xn; r = rnv; J = Jn; rn = rnv.squaredNorm();
        break;
      }
    }
    if (a < 1e-6) break;  // no decrease possible: stuck at a fold
  }
  // Accept only a true root on the orientation-preserving side of the model (unique inverse).
  if (!(rn <= 1e-24 * (1.0 + xd.squaredNorm())) || !(J.determinant() > 0.0) || !x.allFinite() ||
      !detail::radial_monotone(K.distortion, x.squaredNorm()))
    return Status::undistort_failed;
  *xy = x;
  return Status::ok;
}

/// Pixel → unit bearing in camera axes (z > 0). *bearing_c is written only on success.
inline Status unproject(const Intrinsics& K, const Vec2& uv, Vec3* bearing_c) noexcept {
  Vec2 xy;
  const Status s = undistort(K, uv, &xy);
  if (s != Status::ok) return s;
  detail::unit(Vec3(xy.x(), xy.y(), 1.0), bearing_c);  // never zero; safe for pixels far outside
  return Status::ok;
}

}  // namespace relalt
