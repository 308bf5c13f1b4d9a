// relalt/pad.hpp — a landing pad of several square markers (a big one for far away, small ones for
// near, side by side or nested) and h from every visible corner of it in ONE fit.
//
// Frames (docs/design.md, Conventions): NED local; camera OpenCV axes; C_cv maps NED components to
// camera ones; metres and radians.
//
// The pad frame: a plane frame on the pad, origin at the pad's reference point (the landing point),
//   x towards the top of the prints of markers with yaw 0, y to their right, z down into the pad
//   (FRD-like: a pad laid with its x axis to the north has pad coordinates = NED offsets).
// A marker of the pad: its dictionary id, its side s [m] (the outer corners of its black border,
//   as markers.hpp), the pad coordinates (x, y) of its centre and its yaw ψ about the pad's z axis
//   (x towards y: clockwise seen from above). Its corners, in markers.hpp's order (0 top-left,
//   1 top-right, 2 bottom-right, 3 bottom-left of the print), are at
//     (x, y) + R(ψ)·c_k,   c = (+s/2, −s/2), (+s/2, +s/2), (−s/2, +s/2), (−s/2, −s/2),
//     R(ψ) = [[cos ψ, −sin ψ], [sin ψ, cos ψ]]
//   (the print seen from above, not mirrored: clockwise from its top-left).
//
// The fit (estimate_planar): N ≥ 2 image points of known plane coordinates X_i (any number up to
// kMaxPadPoints, so every visible corner of every marker). With the unit normal n of the target
// plane (NED; level ground: down), d = C_cv·n, s_i = (x_i, y_i, 1) the undistorted ray of pixel i,
//   a_i = s_i/(s_i·d)            (unit depth along n, as altitude.hpp and shape.hpp)
//   g_i = B·C_vc·a_i ∈ R²        (B = [e1; e2]: an orthonormal basis of the plane, e1 the north
//                                 projected on the plane (the east when n is north-south), e2 = n × e1)
// and the pad lies in the plane at depth h: h·g_i = R(φ)·X_i + t, i.e. the 2-D similarity
//   g_i = [[α, −β], [β, α]]·X_i + τ,   h = 1/√(α² + β²),   φ = atan2(β, α)
// fitted by weighted linear least squares over the 2N coordinates (4 unknowns α, β, τ; closed form,
// no iteration), weights W_i = Σ_gi⁻¹ from the pixel noise (Σ_gi = J_gi_uv σ² J_gi_uvᵀ). This is
// shape.hpp's model (the points on the plane at depth h), solved for the pad's rotation φ and
// position τ too instead of through the pairwise distances, so its cost is linear in N.
// Exact without noise; for one square marker it gives estimate_shape()'s h up to noise.
//   σ_h: first order, from the pixel noise (the fit's covariance (Gᵀ W G)⁻¹) and the attitude noise
//   (a rotation δθ in NED, uncertainty.hpp's convention, common to every point); with pixel σ = 0 the
//   pixel part is the residuals' (rss/(2N − 4)·(Gᵀ G)⁻¹).
//   χ² = Σ r_iᵀ W_i r_i with dof = 2N − 4 (pixel noise only; 0 when σ = 0), p_value its upper tail.
//   Pad yaw: φ is the angle from e1 to the pad's x axis towards e2 (n = down: the pad x's heading
//   from north, clockwise seen from above); origin_ned = p_c + h·(τ₁e1 + τ₂e2 + n) the pad origin,
//   origin_cov its covariance from the fit's (first order: J·cov(α, β, τ)·Jᵀ; the camera position's
//   own error is not in it).
//
// Per-frame: noexcept and allocation-free (fixed maximum sizes).
#pragma once

#include <array>
#include <cstdint>
#include <limits>

#include "relalt/localization.hpp"
#include "relalt/status.hpp"

namespace relalt {

constexpr int kMaxPadMarkers = 8;
constexpr int kMaxPadPoints = 4 * kMaxPadMarkers;  // 32

/// One marker of a pad (see the header comment for the frame).
struct PadMarker {
  int id = -1;        ///< its index in the pad's dictionary
  double side = 0.0;  ///< outer side of the black border [m]
  double x = 0.0, y = 0.0;  ///< its centre in pad coordinates [m]
  double yaw = 0.0;   ///< about the pad's z axis (x towards y) [rad]
};

/// A landing pad: 1..kMaxPadMarkers markers of one dictionary, distinct ids.
struct MarkerPad {
  int n_markers = 0;
  std::array<PadMarker, kMaxPadMarkers> markers{};

  /// Corner k (0..3, markers.hpp's order) of marker m, pad coordinates [m]; NaN for m or k out of range.
  Vec2 corner(int m, int k) const noexcept;
  /// The marker index with this id, or −1.
  int index_of(int id) const noexcept;
};

/// Status::ok, or why the pad cannot be used: too_few_points (no marker or more than
/// kMaxPadMarkers), bad_length (a side <= 0), non_finite_input, bad_shape (a negative or repeated
/// id).
Status check_pad(const MarkerPad& pad) noexcept;

struct PlanarFitOptions {
  EstimateOptions estimate{};  ///< the per-point checks (horizon) and the rotation tolerance
  double pixel_sigma = 0.0;    ///< σ of each pixel coordinate [px] (0: weights 1, σ from residuals)
  Mat3 attitude_cov = Mat3::Zero();  ///< δθ, NED axes [rad²]
  /// > 0: a fit with p_value below it gets Status::inconsistent_shape. 0: report only.
  double min_p_value = 0.0;
};

/// status ok ⇒ every number finite; otherwise NaN (inconsistent_shape keeps the fit's numbers).
struct PlanarFit {
  Status status = Status::ok;
  int n_points = 0;
  double altitude = std::numeric_limits<double>::quiet_NaN();        ///< h [m]
  double altitude_sigma = std::numeric_limits<double>::quiet_NaN();  ///< σ_h [m]
  double yaw = std::numeric_limits<double>::quiet_NaN();  ///< φ: the pad x axis from e1 [rad]
  Vec3 origin_ned = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());  ///< pad origin [m]
  Mat3 origin_cov = Mat3::Constant(std::numeric_limits<double>::quiet_NaN());  ///< its covariance [m²]
  double rms_residual = std::numeric_limits<double>::quiet_NaN();  ///< of h·g_i − (R X_i + t) [m]
  double chi2 = std::numeric_limits<double>::quiet_NaN();
  int dof = 0;
  double p_value = std::numeric_limits<double>::quiet_NaN();  ///< 1 when dof = 0
};

/// The fit of the header comment: n pixels and their plane coordinates plane_xy [m].
/// Statuses: too_few_points (n < 2 or > kMaxPadPoints), degenerate_shape (coincident plane points),
/// bad_covariance (a σ < 0 or a non-finite or indefinite attitude_cov), check_pose's and the
/// per-point ones (undistort_failed, ray_above_horizon), singular (the fit's normal matrix),
/// inconsistent_shape (the gate).
PlanarFit estimate_planar(const Vec2* pixels, const Vec2* plane_xy, int n, const Intrinsics& K,
                          const Mat3& C_cv, const Vec3& p_c_ned = Vec3::Zero(),
                          const Vec3& n_ned = Vec3::UnitZ(), const PlanarFitOptions& options = {}) noexcept;

/// The pad's corners found in one frame: corners[m] of marker m when found[m].
struct PadCorners {
  std::array<std::array<Vec2, 4>, kMaxPadMarkers> corners{};
  std::array<bool, kMaxPadMarkers> found{};
};

/// The pad fit: estimate_planar() over the corners of every found marker.
struct PadEstimate {
  PlanarFit fit{};
  std::uint32_t markers_used = 0;  ///< bit m: marker m's corners are in the fit
  int n_markers_used = 0;
};

/// check_pad()'s status, too_few_points when no marker is found, else estimate_planar()'s.
PadEstimate estimate_pad(const MarkerPad& pad, const PadCorners& found, const Intrinsics& K,
                         const Mat3& C_cv, const Vec3& p_c_ned = Vec3::Zero(),
                         const Vec3& n_ned = Vec3::UnitZ(), const PlanarFitOptions& options = {}) noexcept;

}  // namespace relalt
