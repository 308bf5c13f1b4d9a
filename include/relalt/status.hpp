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

// Header-only (constexpr) so that relalt::estimator needs no compiled source.

/// Stable snake_case name of a status, e.g. "ray_above_horizon".
constexpr const char* to_string(Status s) noexcept {
  switch (s) {
    case Status::ok: return "ok";
    case Status::non_finite_input: return "non_finite_input";
    case Status::bad_length: return "bad_length";
    case Status::bad_intrinsics: return "bad_intrinsics";
    case Status::bad_rotation: return "bad_rotation";
    case Status::bad_plane_normal: return "bad_plane_normal";
    case Status::bad_altitude: return "bad_altitude";
    case Status::bad_time: return "bad_time";
    case Status::undistort_failed: return "undistort_failed";
    case Status::behind_camera: return "behind_camera";
    case Status::ray_above_horizon: return "ray_above_horizon";
    case Status::coincident_points: return "coincident_points";
    case Status::singular: return "singular";
    case Status::bad_covariance: return "bad_covariance";
    case Status::rejected_outlier: return "rejected_outlier";
    case Status::not_initialized: return "not_initialized";
    case Status::stale_telemetry: return "stale_telemetry";
    case Status::telemetry_gap: return "telemetry_gap";
    case Status::too_few_points: return "too_few_points";
    case Status::bad_shape: return "bad_shape";
    case Status::degenerate_shape: return "degenerate_shape";
    case Status::inconsistent_shape: return "inconsistent_shape";
    case Status::unknown_dictionary: return "unknown_dictionary";
    case Status::marker_not_found: return "marker_not_found";
  }
  return "unknown";
}

/// One sentence a user can act on.
constexpr const char* describe(Status s) noexcept {
  switch (s) {
    case Status::ok: return "success";
    case Status::non_finite_input: return "an input contains NaN or Inf, or is so large or small that a result is not representable";
    case Status::bad_length: return "the target length must be finite and > 0";
    case Status::bad_intrinsics: return "the intrinsics need finite fx > 0, fy > 0, cx, cy and distortion";
    case Status::bad_rotation: return "the rotation matrix is not orthonormal with det +1";
    case Status::bad_plane_normal: return "the plane normal must be finite and non-zero";
    case Status::bad_altitude: return "the altitude must be finite and > 0";
    case Status::bad_time: return "time stamps must increase";
    case Status::undistort_failed: return "the pixel lies outside the region where the distortion model can be inverted";
    case Status::behind_camera: return "a point lies behind the camera";
    case Status::ray_above_horizon: return "a ray points at or above the horizon (it never meets the target plane)";
    case Status::coincident_points: return "the two image points coincide";
    case Status::singular: return "the formula is singular at this input";
    case Status::bad_covariance: return "a covariance must be finite, symmetric and positive semi-definite, and a sigma finite and >= 0";
    case Status::rejected_outlier: return "the measurement failed the filter's innovation gate and was ignored";
    case Status::not_initialized: return "the filter has no valid state yet (never updated, reset, or timed out)";
    case Status::stale_telemetry: return "no telemetry brackets the requested time (outside the buffer or buffer empty)";
    case Status::telemetry_gap: return "the requested time falls in a telemetry gap larger than allowed";
    case Status::too_few_points: return "a known shape needs at least 2 points (at most kMaxShapePoints)";
    case Status::bad_shape: return "the shape does not match the pixels (count), or a pair is out of range, repeated, (i, i), or a point is in no pair";
    case Status::degenerate_shape: return "the shape's points coincide or are all collinear";
    case Status::inconsistent_shape: return "the pixels, attitude and shape disagree beyond the noise model (chi-square gate)";
    case Status::unknown_dictionary: return "the marker dictionary is not one OpenCV's aruco module knows";
    case Status::marker_not_found: return "the requested marker is not in the frame";
  }
  return "unknown status";
}

}  // namespace relalt
