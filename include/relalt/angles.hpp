// relalt/angles.hpp — the paper's Eqs. 6–10, done right.
//
// The local vertical ("down", the paper's vector j) in camera axes is d = C_cv · e3; only its
// direction matters, so the paper's Eq. 14 for |j| is not needed (and is wrong in general:
// see paper.hpp). For a tilted target plane with unit normal n (NED, pointing from the camera
// towards the plane) use d = C_cv · n.
//   cos α = ŝ·d̂  (Eq. 7),  cos β = t̂·d̂  (Eq. 8),  cos δ = ŝ·t̂  (Eq. 6)
#pragma once

#include "relalt/frames.hpp"

namespace relalt {

/// d = C_cv · e3: NED "down" in camera axes (the direction of the paper's j, Eqs. 9–10).
inline Vec3 vertical_in_camera(const Mat3& C_cv) noexcept { return C_cv.col(2); }

/// d = C_cv · n: a target-plane normal (NED) in camera axes.
inline Vec3 normal_in_camera(const Mat3& C_cv, const Vec3& n_ned) noexcept { return C_cv * n_ned; }

struct Cosines {
  double alpha = 0.0;  ///< angle between ray 1 and the plane normal
  double beta = 0.0;   ///< angle between ray 2 and the plane normal
  double delta = 0.0;  ///< angle between the two rays
};

/// Eqs. 6–8 for bearings s, t and normal d of any non-zero length.
inline Cosines cosines(const Vec3& s_c, const Vec3& t_c, const Vec3& d_c) noexcept {
  const Vec3 s = s_c.normalized(), t = t_c.normalized(), d = d_c.normalized();
  return Cosines{s.dot(d), t.dot(d), s.dot(t)};
}

}  // namespace relalt
