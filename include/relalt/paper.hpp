// relalt/paper.hpp — the paper's literal Eqs. 14–15, for reference and regression tests only.
//
//   j_vz = 2f / (tr C_cv − 1)                                   (Eq. 14)
//   j_c  = C_cv · [0, 0, j_vz]ᵀ,  cos α, cos β from Eqs. 7–8 with j_c (signed)
//   h    = cos α · sqrt(l² / (1 + (cos α/cos β)² − 2 (cos α/cos β) cos δ))   (Eq. 15)
//
// Eq. 14 is WRONG in general: 2f/(tr C_cv − 1) equals f/cos σ only when the optical axis' tilt
// equals the principal rotation angle of C_cv, and its sign flips whenever tr C_cv < 1 (e.g. a
// nadir camera with heading beyond ±90°, OpenCV mount: tr = 1 − 2 sin ψ), so Eq. 15 then returns
// −h. The sign enters cos α and cos β; their ratio hides it, the leading cos α does not.
// Use altitude_from_bearings() instead. At tr C_cv = 1 the formula is singular.
#pragma once

#include "relalt/altitude.hpp"

namespace relalt {

struct PaperResult {
  Status status = Status::ok;
  double jvz = std::numeric_limits<double>::quiet_NaN();       ///< Eq. 14
  double altitude = std::numeric_limits<double>::quiet_NaN();  ///< Eq. 15, sign as the paper gives it
};

/// Literal Eq. 14 + Eq. 15. s_c, t_c: image-plane vectors [s_x, s_y, f] in camera axes.
inline PaperResult paper_altitude(const Vec3& s_c, const Vec3& t_c, const Mat3& C_cv, double f,
                                  double length) noexcept {
  PaperResult r;
  if (!(s_c.allFinite() && t_c.allFinite() && C_cv.allFinite() && std::isfinite(f) &&
        std::isfinite(length))) {
    r.status = Status::non_finite_input;
    return r;
  }
  const double den = C_cv.trace() - 1.0;
  if (!(std::abs(den) > 1e-12)) {
    r.status = Status::singular;
    return r;
  }
  r.jvz = 2.0 * f / den;
  const Vec3 j_c = C_cv * Vec3(0.0, 0.0, r.jvz);
  const double ca = s_c.dot(j_c) / (s_c.norm() * j_c.norm());
  const double cb = t_c.dot(j_c) / (t_c.norm() * j_c.norm());
  const double cd = s_c.dot(t_c) / (s_c.norm() * t_c.norm());
  const double q = ca / cb;
  const double rad = 1.0 + q * q - 2.0 * q * cd;
  if (!(rad > 0.0) || !std::isfinite(q)) {
    r.status = Status::singular;
    return r;
  }
  r.altitude = ca * std::sqrt(length * length / rad);
  return r;
}

}  // namespace relalt
