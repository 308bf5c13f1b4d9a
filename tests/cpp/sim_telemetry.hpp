// The simulator's telemetry sample as the pipeline takes it, and the pipeline options of a
// scenario (shared by the pipeline tests).
#pragma once

#include <algorithm>

#include "relalt/pipeline.hpp"
#include "relalt/sim.hpp"
#include "relalt/telemetry.hpp"

namespace relalt::test {

inline TelemetrySample to_sample(const sim::TelemetrySample& s) {
  TelemetrySample o;
  o.t = s.stamp;
  o.q_vb = Eigen::Quaterniond(s.q_vb(0), s.q_vb(1), s.q_vb(2), s.q_vb(3));
  o.azimuth = s.gimbal_azimuth;
  o.elevation = s.gimbal_elevation;
  o.p_ned = s.uav_ned;
  o.altitude = s.camera_altitude;
  return o;
}

/// The scenario's latency and lever arms, its telemetry noise as the pipeline's (the attitude's at
/// least min_attitude: the filter needs a covariance), `pixel` the pixels' σ.
inline PipelineOptions sim_pipeline_options(const sim::Scenario& sc, double pixel, double min_attitude) {
  PipelineOptions o;
  o.telemetry.latency = sc.timing.camera_latency;
  o.lever_body = sc.trajectory.lever_body;
  o.lever_gimbal = sc.trajectory.lever_gimbal;
  o.noise.pixel = pixel;
  o.noise.attitude = std::max(sc.noise.attitude, min_attitude);
  o.noise.gimbal = sc.noise.gimbal;
  o.noise.position = sc.noise.position;
  return o;
}

}  // namespace relalt::test
