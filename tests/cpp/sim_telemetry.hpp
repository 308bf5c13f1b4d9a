// The simulator's telemetry sample as the pipeline takes it (shared by the pipeline tests).
#pragma once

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

}  // namespace relalt::test
