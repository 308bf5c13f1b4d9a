// relalt/altitude.hpp — relative altitude from two bearings and a known length (paper §IV).
//
// Geometry (DESIGN §2): unit bearings ŝ, t̂ of the target's two points in camera axes, and
// the plane normal d̂ in camera axes (d = C_cv·e3 for level ground). Scale each ray to unit
// depth along d̂:  a = ŝ/(ŝ·d̂),  b = t̂/(t̂·d̂).  The points are P = h·a, Q = h·b, and
// |P − Q| = l gives
//        h = l / ‖a − b‖,
// algebraically equal to the paper's Eq. 15 (expand ‖a − b‖²) but cheaper and free of its
// cancellation. Ranges (the paper's depths, Eqs. 3–4): λ1 = h/cos α, λ2 = h/cos β.
// With a tilted plane h is the distance from the camera to that plane along its normal.
//
// Header-only, noexcept, no allocation. Every degenerate case has its own Status.
#pragma once

#include <limits>

#include "relalt/angles.hpp"
#include "relalt/status.hpp"

namespace relalt {

struct AltitudeOptions {
  double min_cos = 1e-6;         ///< a ray with cos(angle to the normal) <= this is "at the horizon"
  double min_separation = 1e-10; ///< ‖a − b‖ (unit-depth units, i.e. relative to h) below this: coincident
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
  const double dn = d_c.norm();
  if (!(dn > 0.0)) {
    r.status = Status::bad_plane_normal;
    return r;
  }
  const double sn = s_c.norm(), tn = t_c.norm();
  if (!(sn > 0.0 && tn > 0.0 && s_c.z() > 0.0 && t_c.z() > 0.0)) {
    r.status = Status::behind_camera;
    return r;
  }
  const Vec3 s = s_c / sn, t = t_c / tn, d = d_c / dn;
  r.cos = Cosines{s.dot(d), t.dot(d), s.dot(t)};
  if (!(r.cos.alpha > opt.min_cos && r.cos.beta > opt.min_cos)) {
    r.status = Status::ray_above_horizon;
    return r;
  }
  r.a_c = s / r.cos.alpha;
  r.b_c = t / r.cos.beta;
  const double sep = (r.a_c - r.b_c).norm();
  if (!(sep > opt.min_separation)) {
    r.status = Status::coincident_points;
    return r;
  }
  r.altitude = length / sep;
  r.depths = Vec2(r.altitude / r.cos.alpha, r.altitude / r.cos.beta);
  return r;
}

}  // namespace relalt
