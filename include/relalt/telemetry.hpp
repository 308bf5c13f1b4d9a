// relalt/telemetry.hpp — time-stamped attitude, gimbal and position samples, queried at a frame's
// capture time (ArduPilot's PLND_LAG, PX4's out-of-sequence fusion: the image is older than the
// newest attitude).
//
// Frames (docs/design.md, Conventions): NED local (x north, y east, z down); body FRD; the attitude is the Hamilton
// quaternion q_vb (w, x, y, z) rotating body vectors into NED, as PX4's vehicle_attitude.q, so
// C_bv = R(q_vb)ᵀ (frames.hpp); or 3-2-1 Euler angles (roll φ, pitch θ, yaw ψ), converted here as
// q_vb = q_z(ψ) ⊗ q_y(θ) ⊗ q_x(φ). Gimbal azimuth/elevation as frames.hpp (+elevation = down).
// Altitude is the optional absolute altitude [m, up] (NaN when not available).
//
// Query at time t (capture time = frame time − TelemetryOptions::latency):
//   bracketing samples k, k+1 with t_k <= t <= t_k+1, s = (t − t_k)/(t_k+1 − t_k):
//     attitude  q = slerp(q_k, q_k+1, s) (shortest arc)  — exact for a constant body rate
//     azimuth   az_k + s·wrap(az_k+1 − az_k)  (wrap into (−π, π]: crossing ±π takes the short way)
//     elevation, position, altitude: linear (altitude NaN if either sample lacks it), without
//     overflow for samples near ±DBL_MAX: a status ok result is always finite
//   t outside [oldest, newest] or the buffer empty → Status::stale_telemetry;
//   t_k+1 − t_k > max_gap (or infinite, or max_gap NaN) → Status::telemetry_gap;
//   a sample not later than the newest (non-increasing time stamps) → push() returns
//   Status::bad_time and the buffer is unchanged.
// Fixed-capacity ring buffer: allocation only in the constructor; a push into a full buffer
// drops the oldest sample. push() and the queries are noexcept and allocate nothing.
#pragma once

#include <Eigen/Geometry>
#include <cstddef>
#include <limits>
#include <vector>

#include "relalt/frames.hpp"
#include "relalt/status.hpp"

namespace relalt {

struct TelemetrySample {
  double t = std::numeric_limits<double>::quiet_NaN();  ///< time stamp [s]
  Eigen::Quaterniond q_vb = Eigen::Quaterniond::Identity();  ///< body → NED (Hamilton)
  double azimuth = 0.0;    ///< gimbal azimuth [rad]
  double elevation = 0.0;  ///< gimbal elevation [rad], +π/2 = nadir with a level body
  /// UAV (or camera) position, NED [m]; all three NaN: unknown (no fix; h needs none)
  Vec3 p_ned = Vec3::Zero();
  double altitude = std::numeric_limits<double>::quiet_NaN();  ///< absolute altitude [m, up]; NaN: none

  /// A sample from 3-2-1 Euler angles [rad].
  static TelemetrySample from_euler(double t, double roll, double pitch, double yaw, double azimuth,
                                    double elevation, const Vec3& p_ned,
                                    double altitude = std::numeric_limits<double>::quiet_NaN()) noexcept;
};

/// q_vb = q_z(yaw) ⊗ q_y(pitch) ⊗ q_x(roll): the quaternion whose body_from_ned_quaternion() is
/// body_from_ned(roll, pitch, yaw).
Eigen::Quaterniond quaternion_from_euler(double roll, double pitch, double yaw) noexcept;

/// (roll, pitch, yaw) of C_bv (3-2-1; pitch in [−π/2, π/2]).
Vec3 euler_from_body_from_ned(const Mat3& C_bv) noexcept;

struct TelemetryOptions {
  double latency = 0.0;  ///< camera latency [s]: a frame stamped t was captured at t − latency
  double max_gap = 0.5;  ///< [s]: bracketing samples further apart than this → telemetry_gap

  /// Finite latency (either sign), finite max_gap > 0.
  bool valid() const noexcept;
};

/// Telemetry interpolated at one instant. Numbers are NaN when status != ok.
struct TelemetryState {
  Status status = Status::stale_telemetry;
  double t = std::numeric_limits<double>::quiet_NaN();  ///< the instant (capture time)
  Eigen::Quaterniond q_vb = Eigen::Quaterniond(Eigen::Vector4d::Constant(std::numeric_limits<double>::quiet_NaN()));
  double azimuth = std::numeric_limits<double>::quiet_NaN();
  double elevation = std::numeric_limits<double>::quiet_NaN();
  Vec3 p_ned = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  double altitude = std::numeric_limits<double>::quiet_NaN();  ///< NaN also when a sample lacked it

  /// C_bv = R(q_vb)ᵀ.
  Mat3 C_bv() const noexcept { return q_vb.toRotationMatrix().transpose(); }
  /// C_gb(azimuth, elevation).
  Mat3 C_gb() const noexcept { return gimbal_from_body(azimuth, elevation); }
  /// C_cv = C_cg · C_gb · C_bv.
  Mat3 C_cv(Mount mount = Mount::opencv) const noexcept {
    return camera_from_gimbal(mount) * C_gb() * C_bv();
  }
  /// (roll, pitch, yaw) [rad].
  Vec3 euler() const noexcept { return euler_from_body_from_ned(C_bv()); }
};

class TelemetryBuffer {
 public:
  /// Space for `capacity` samples (>= 2; smaller is raised to 2), allocated here and only here.
  explicit TelemetryBuffer(std::size_t capacity = 512, const TelemetryOptions& options = {});

  /// Append a sample. Status::bad_time unless s.t is later than the newest sample;
  /// Status::non_finite_input for a NaN/Inf (altitude may be NaN); Status::bad_rotation for a
  /// zero quaternion. The quaternion is normalized. A full buffer drops its oldest sample.
  Status push(const TelemetrySample& s) noexcept;

  /// Interpolated telemetry at time t.
  TelemetryState at(double t) const noexcept;

  /// Interpolated telemetry at a frame's capture time: at(frame_time − latency).
  TelemetryState at_frame(double frame_time) const noexcept { return at(frame_time - opt_.latency); }

  std::size_t size() const noexcept { return size_; }
  std::size_t capacity() const noexcept { return buf_.size(); }
  bool empty() const noexcept { return size_ == 0; }
  /// i-th sample, 0 = oldest (i < size()).
  const TelemetrySample& sample(std::size_t i) const noexcept { return buf_[(head_ + i) % buf_.size()]; }
  double oldest_time() const noexcept;  ///< NaN when empty
  double newest_time() const noexcept;  ///< NaN when empty
  void clear() noexcept { head_ = size_ = 0; }

  const TelemetryOptions& options() const noexcept { return opt_; }
  void set_options(const TelemetryOptions& o) noexcept { opt_ = o; }

 private:
  std::vector<TelemetrySample> buf_;
  std::size_t head_ = 0, size_ = 0;
  TelemetryOptions opt_;
};

}  // namespace relalt
