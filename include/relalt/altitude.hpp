// relalt/altitude.hpp — relative altitude from two bearings and a known length (paper §IV).
//
// Geometry (docs/design.md, The math): unit bearings ŝ, t̂ of the target's two points in camera axes, and
// the plane normal d̂ in camera axes (d = C_cv·e3 for level ground). Scale each ray to unit
// depth along d̂:  a = ŝ/(ŝ·d̂),  b = t̂/(t̂·d̂).  The points are P = h·a, Q = h·b, and
// |P − Q| = l gives
//        h = l / ‖a − b‖,
// algebraically equal to the paper's Eq. 15 (expand ‖a − b‖²) but cheaper and free of its
// cancellation. Ranges (the paper's depths, Eqs. 3–4): λ1 = h/cos α, λ2 = h/cos β.
// With a tilted plane h is the distance from the camera to that plane along its normal.
//
// Header-only, noexcept, no allocation. Every degenerate case has its own Status; status ok
// guarantees a finite, normal h > 0 and finite depths (inputs so large or small that they are
// not representable give non_finite_input), and a failure leaves every number NaN.
#pragma once

#include <limits>

#include "relalt/angles.hpp"
#include "relalt/status.hpp"

namespace relalt {

struct AltitudeOptions {
  double min_cos = 1e-6;         ///< a ray with cos(angle to the normal) <= this is "at the horizon"
                                 ///< (cos <= 0 is rejected whatever this says)
  double min_separation = 1e-10; ///< ‖a − b‖ (unit-depth units, i.e. relative to h) below this: coincident
                                 ///< (0 is rejected whatever this says)
};

struct AltitudeResult {
  Status status = Status::ok;
  double altitude = std::numeric_limits<double>::quiet_NaN();  ///< h [m] along the normal
  Vec2 depths = Vec2::Constant(std::numeric_limits<double>::quiet_NaN());  ///< ranges λ1, λ2 [m]
  Cosines cos{};   ///< cos α, cos β, cos δ
  Vec3 a_c = Vec3::Zero();  ///< ray 1 scaled to unit depth along the normal (camera axes)
  Vec3 b_c = Vec3::Zero();  ///< ray 2 scaled to unit depth
};

/// h from two bearings (any non-zero length, z > 0), the normal d_c (any non-zero length) and
/// the target length l > 0.
inline AltitudeResult altitude_from_bearings(const Vec3& s_c, const Vec3& t_c, const Vec3& d_c,
                                             double length,
                                             const AltitudeOptions& opt = {}) noexcept {
  AltitudeResult r;
  if (!(s_c.allFinite() && t_c.allFinite() && d_c.allFinite() && std::isfinite(length))) {
    r.status = Status::non_finite_input;
    return r;
  }
  if (!(length > 0.0)) {
    r.status = Status::bad_length;
    return r;
  }
  Vec3 s, t, d;  // unit vectors; the norms cannot overflow or underflow (detail::unit)
  if (!detail::unit(d_c, &d)) {
    r.status = Status::bad_plane_normal;
    return r;
  }
  if (!(s_c.z() > 0.0 && t_c.z() > 0.0 && detail::unit(s_c, &s) && detail::unit(t_c, &t))) {
    r.status = Status::behind_camera;
    return r;
  }
  r.cos = Cosines{s.dot(d), t.dot(d), s.dot(t)};
  // cos > 0 whatever the options say: a ray at or above the horizon never meets the plane.
  if (!(r.cos.alpha > opt.min_cos && r.cos.beta > opt.min_cos && r.cos.alpha > 0.0 && r.cos.beta > 0.0)) {
    r.status = Status::ray_above_horizon;
    return r;
  }
  const Vec3 a = s / r.cos.alpha, b = t / r.cos.beta;
  if (!(a.allFinite() && b.allFinite())) {  // only with min_cos ~ 0: the ray grazes the horizon
    r.status = Status::ray_above_horizon;
    return r;
  }
  const double sep = (a - b).norm();
  if (!(sep > opt.min_separation && sep > 0.0)) {
    r.status = Status::coincident_points;
    return r;
  }
  const double h = length / sep;
  const Vec2 depths(h / r.cos.alpha, h / r.cos.beta);
  // Out of range: h overflows, underflows or is subnormal (e.g. l = 1e300 with nearly
  // coincident points, l = 1e-320), or a depth overflows. Never an ok with inf or 0.
  if (!(std::isnormal(h) && depths.allFinite())) {
    r.status = Status::non_finite_input;
    return r;
  }
  r.a_c = a;
  r.b_c = b;
  r.altitude = h;
  r.depths = depths;
  return r;
}

}  // namespace relalt
