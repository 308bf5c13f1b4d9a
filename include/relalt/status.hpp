// relalt/status.hpp — the outcome of every relalt computation.
//
// Per-frame math never throws and never hands on a NaN silently: it returns a result
// whose `status` says why it failed, and whose numbers are NaN only when status != ok.
#pragma once

#include <cstdint>

namespace relalt {

enum class Status : std::uint8_t {
  ok = 0,
  non_finite_input,   ///< a NaN or Inf in any numeric input, or finite input out of range (a result
                      ///< would overflow, underflow to 0 or be subnormal, e.g. l = 1e300)
  bad_length,         ///< target length l <= 0
  bad_intrinsics,     ///< fx, fy <= 0 or non-finite intrinsics/distortion
  bad_rotation,       ///< C_cv not orthonormal (beyond tolerance) or det < 0
  bad_plane_normal,   ///< plane normal zero or non-finite
  bad_altitude,       ///< a given altitude h <= 0 (flat-earth localization)
  bad_time,           ///< non-positive time step
  undistort_failed,   ///< pixel outside the invertible region of the distortion model
  behind_camera,      ///< a bearing with non-positive depth along the optical axis
  ray_above_horizon,  ///< a ray at or above the horizon (cos angle to the plane normal <= eps)
  coincident_points,  ///< the two points (scaled to unit depth) coincide
  singular,           ///< a formula is singular at this input (the paper's Eq. 14 at tr C_cv = 1)
  bad_covariance,     ///< a covariance or σ is non-finite, asymmetric, negative or indefinite
  rejected_outlier,   ///< the filter's innovation gate rejected the measurement
  not_initialized,    ///< the filter holds no valid state (never updated, reset, or timed out)
  stale_telemetry,    ///< the query time lies outside the telemetry buffer (or it is empty)
  telemetry_gap,      ///< the query time falls in a gap between samples larger than allowed
  too_few_points,     ///< a known shape needs at least 2 points (and at most kMaxShapePoints)
  bad_shape,          ///< a shape's points or pairs are invalid (N differs from the pixels', an index
                      ///< out of range, a repeated pair, a pair (i, i), a point in no pair)
  degenerate_shape,   ///< the shape's points coincide or are all collinear
  inconsistent_shape, ///< the known-shape fit failed its consistency (chi-square) gate
  unknown_dictionary, ///< a marker dictionary name that OpenCV's aruco does not have
  marker_not_found,   ///< the requested marker is not in the frame
};

/// Stable snake_case name of a status, e.g. "ray_above_horizon".
const char* to_string(Status s) noexcept;

/// One sentence a user can act on.
const char* describe(Status s) noexcept;

}  // namespace relalt
