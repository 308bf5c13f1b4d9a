// target_altitude_module.hpp — relalt's estimator as a fixed-rate flight-software module, written
// the way PX4 modules are: plain-struct inputs and outputs (uORB-style topics), all state in the
// object (no heap, no exceptions, no RTTI, no iostream), a status checked every cycle and
// counted, never a NaN published as valid.
//
// Each cycle: attitude (PX4's vehicle_attitude q: Hamilton, body FRD → NED), gimbal angles,
// camera position (NED) and absolute altitude, and the tracker's two pixels of the target (of
// known length l) → estimate_with_uncertainty() (relalt/uncertainty.hpp), the target filter's
// update (relalt/filter.hpp) and the ground elevation A_c − h. Published: the target's filtered
// position and velocity with covariance, h and σ_h, the ground elevation.
#pragma once

#include <relalt/estimator.hpp>

#include <cstdint>

namespace onboard {

struct AttitudeTopic {   // PX4 vehicle_attitude (subset)
  std::uint64_t timestamp_us = 0;
  double q[4] = {1, 0, 0, 0};  ///< body FRD → NED, Hamilton (w, x, y, z)
};

struct GimbalTopic {     // PX4 gimbal_device_attitude_status, as azimuth/elevation [rad]
  double azimuth = 0.0;
  double elevation = 0.0;
};

struct CameraPositionTopic {  // camera centre (vehicle_local_position + lever arms), NED [m]
  double p_ned[3] = {0, 0, 0};
  double altitude_amsl = 0.0;        ///< camera absolute altitude [m, up]
  double altitude_amsl_sigma = 1.0;  ///< its σ [m]
};

struct TrackedPixelsTopic {  // the tracker's output for this frame
  std::uint64_t timestamp_us = 0;
  bool valid = false;
  double uv1[2] = {0, 0}, uv2[2] = {0, 0};  ///< [px], OpenCV convention (docs/design.md, Conventions)
};

struct TargetTopic {  // what the module publishes
  std::uint64_t timestamp_us = 0;
  relalt::Status status = relalt::Status::not_initialized;  ///< this cycle's estimate
  bool position_valid = false;       ///< the filter holds a target state
  double p_ned[3] = {0, 0, 0};       ///< filtered target position [m]
  double v_ned[3] = {0, 0, 0};       ///< filtered target velocity [m/s]
  double p_var[3] = {0, 0, 0};       ///< diagonal of its covariance [m²]
  bool altitude_valid = false;       ///< h and σ_h below are this cycle's
  double altitude = 0.0;             ///< h: camera height above the target [m]
  double altitude_sigma = 0.0;       ///< σ_h [m]
  bool ground_valid = false;
  double ground_elevation = 0.0;     ///< [m, up], filtered
};

struct ModuleConfig {
  relalt::Intrinsics K{};
  double target_length = 4.5;              ///< l [m]
  double pixel_sigma = 1.0;                ///< tracker noise [px]
  double attitude_sigma = 0.003;           ///< per axis [rad]
  double camera_sigma = 0.5;               ///< camera position σ per axis [m]
  relalt::FilterOptions filter{};
};

/// Counters of what happened, per Status (for a health topic / the log).
struct ModuleHealth {
  std::uint32_t cycles = 0;
  std::uint32_t estimates_ok = 0;
  std::uint32_t no_pixels = 0;
  std::uint32_t by_status[32] = {};  ///< estimate or filter status of each cycle that had pixels
};

class TargetAltitudeModule {
 public:
  /// Start-up: validates the configuration once (Status::ok or why not); nothing is allocated.
  relalt::Status init(const ModuleConfig& config) noexcept;

  /// One cycle. Returns this cycle's status (ok, or the first failure: bad input, estimate, filter).
  relalt::Status cycle(const AttitudeTopic& att, const GimbalTopic& gimbal,
                       const CameraPositionTopic& cam, const TrackedPixelsTopic& px,
                       TargetTopic* out) noexcept;

  const ModuleHealth& health() const noexcept { return health_; }

 private:
  ModuleConfig cfg_{};
  relalt::NoiseModel noise_{};
  relalt::TargetFilter filter_{};
  ModuleHealth health_{};
  bool ready_ = false;
};

}  // namespace onboard
