#include "target_altitude_module.hpp"

#include <cmath>

namespace onboard {

using relalt::Status;

relalt::Status TargetAltitudeModule::init(const ModuleConfig& config) noexcept {
  ready_ = false;
  if (!config.K.valid()) return Status::bad_intrinsics;
  if (!(config.target_length > 0.0 && std::isfinite(config.target_length))) return Status::bad_length;
  if (!config.filter.valid()) return Status::bad_covariance;
  cfg_ = config;
  noise_ = relalt::NoiseModel::pixels(config.pixel_sigma);
  noise_.attitude_cov = relalt::Mat3::Identity() * (config.attitude_sigma * config.attitude_sigma);
  noise_.camera_cov = relalt::Mat3::Identity() * (config.camera_sigma * config.camera_sigma);
  const Status ns = relalt::check_noise(noise_);
  if (ns != Status::ok) return ns;
  filter_ = relalt::TargetFilter(config.filter);
  health_ = ModuleHealth{};
  ready_ = true;
  return Status::ok;
}

relalt::Status TargetAltitudeModule::cycle(const AttitudeTopic& att, const GimbalTopic& gimbal,
                                           const CameraPositionTopic& cam,
                                           const TrackedPixelsTopic& px, TargetTopic* out) noexcept {
  if (out == nullptr) return Status::non_finite_input;
  *out = TargetTopic{};
  out->timestamp_us = att.timestamp_us;
  if (!ready_) return out->status = Status::not_initialized;
  ++health_.cycles;
  const double t = 1e-6 * static_cast<double>(att.timestamp_us);

  Status s = Status::ok;
  if (!px.valid) {  // no target this frame: the filter only predicts
    ++health_.no_pixels;
    s = filter_.valid() ? filter_.predict(t) : Status::not_initialized;
  } else {
    const relalt::Mat3 C_cv = relalt::camera_from_gimbal() *
                              relalt::gimbal_from_body(gimbal.azimuth, gimbal.elevation) *
                              relalt::body_from_ned_quaternion(att.q[0], att.q[1], att.q[2], att.q[3]);
    const relalt::Vec3 p_c(cam.p_ned[0], cam.p_ned[1], cam.p_ned[2]);
    const relalt::EstimateWithCovariance e = relalt::estimate_with_uncertainty(
        relalt::Vec2(px.uv1[0], px.uv1[1]), relalt::Vec2(px.uv2[0], px.uv2[1]), cfg_.K, C_cv,
        cfg_.target_length, noise_, p_c);
    s = e.status;
    if (s == Status::ok) {
      ++health_.estimates_ok;
      out->altitude_valid = true;
      out->altitude = e.altitude;
      out->altitude_sigma = e.altitude_sigma;
      const relalt::FilterUpdate u = filter_.update(t, e);
      // A rejected outlier is a status worth counting, not a failure of the module.
      if (u.status != Status::ok) s = u.status;
      filter_.update_ground(t, cam.altitude_amsl, cam.altitude_amsl_sigma, e);
    } else if (filter_.valid()) {
      filter_.predict(t);  // keep the state's time; the bad frame is counted below
    }
    ++health_.by_status[static_cast<unsigned>(s) & 31u];
  }
  out->status = s;
  if (filter_.valid()) {
    out->position_valid = true;
    const relalt::Vec3 p = filter_.position(), v = filter_.velocity();
    const relalt::Mat3 P = filter_.position_cov();
    for (int i = 0; i < 3; ++i) {
      out->p_ned[i] = p[i];
      out->v_ned[i] = v[i];
      out->p_var[i] = P(i, i);
    }
  }
  if (filter_.ground_valid()) {
    out->ground_valid = true;
    out->ground_elevation = filter_.ground_elevation();
  }
  return s;
}

}  // namespace onboard
